// `hanimcap import` end to end: a rendered session's cameras exported to videos (MJPEG AVI, MPEG-4
// MP4, and one started late as MJPEG Matroska), imported, then detected and solved like the
// original, within a measured bound of the original's error, the late one only with its offset;
// and bad command lines get a message.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "capture/session_reader.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;
using test_util::Hanimcap;

constexpr double kFps = 10;

class ImportCli : public test_util::TempDirTest {
 protected:
  // The desk2 rig's 2 cameras (1280x720), 1 s of walking at 10 fps.
  void SetUp() override {
    TempDirTest::SetUp();
    original_ = dir_ / "walk";
    const auto r =
        Hanimcap("render --motion walk --rig " + std::string(HANIMCAP_SOURCE_DIR) +
                 "/calib/rigs/desk2.yaml --markers default --seconds 1 --fps 10 --drop 0 --seed 3 --quiet --out " +
                 original_.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }

  // Camera `camera` of the rendered session from frame `first` on, as a video file.
  std::string Export(int camera, size_t first, const std::string& file, const char* fourcc) {
    capture::SessionReader reader(original_.string());
    const capture::CameraInfo& cam = reader.cameras().at(camera);
    const std::string path = (dir_ / file).string();
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), kFps,
                      {cam.width, cam.height}, false);
    EXPECT_TRUE(w.isOpened()) << "this OpenCV cannot write " << fourcc << " to " << file;
    for (size_t i = first; i < reader.num_frames(camera); ++i) w.write(reader.ReadFrame(camera, i).gray);
    return path;
  }

  // Solves SESSION with the rendered rig, marker set and true subject, from its detections alone
  // (what the import changes; the predicted sightings' few extra tags in 10 frames would hide it),
  // and scores it against the rendered truth: MPJPE, mm.
  double SolveAndScore(const fs::path& session) {
    const std::string motion = session.string() + ".json";
    const fs::path truth = original_ / "truth" / "subject.yaml";
    auto r = Hanimcap("solve " + session.string() + " --rig " + (original_ / "rig.yaml").string() + " --markers " +
                      (original_ / "markers.yaml").string() + " --subject " + truth.string() +
                      " --no-predicted-sightings --quiet --out " + motion);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    r = Hanimcap("eval " + original_.string() + " " + motion + " --subject " + truth.string(), false);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json e = nlohmann::json::parse(r.output);
    EXPECT_EQ(e["frames"].get<int>(), 10) << e.dump();
    return e["mpjpe_mm"].get<double>();
  }

  fs::path original_;
};

TEST_F(ImportCli, ImportedVideosDetectAndSolveLikeTheRenderedSession) {
  const std::string a = Export(0, 0, "cam0.avi", "MJPG");
  const std::string b = Export(1, 0, "cam1.mp4", "mp4v");
  // cam1 again, as if started 0.2 s (2 frames) after cam0.
  const std::string late = Export(1, 2, "cam1-late.mkv", "MJPG");
  // Where the session's clock starts is arbitrary (solve and eval count from the first frame).
  const fs::path both = dir_ / "both";
  auto r = Hanimcap("import " + a + " " + b + " --offset 1.5 --offset 1.5 --out " + both.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 cameras, 20 frames, 0.900 s (1.500 to 2.400 s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cam0: " + a +
                          " (MJPG, 1280x720, 10 fps): 10 frames, 1.500 to 2.400 s, JPEG packets passed through"),
            std::string::npos)
      << r.output;
  EXPECT_NE(
      r.output.find("cam1: " + b + " (mp4v, 1280x720, 10 fps): 10 frames, 1.500 to 2.400 s, decoded and re-encoded"),
      std::string::npos)
      << r.output;
  const fs::path offset = dir_ / "offset", unshifted = dir_ / "unshifted";
  r = Hanimcap("import " + a + " " + late + " --offset 1.5 --offset 1.7 --quiet --out " + offset.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = Hanimcap("import " + a + " " + late + " --offset 1.5 --offset 1.5 --quiet --out " + unshifted.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;

  capture::SessionReader reader(offset.string());
  EXPECT_EQ(reader.manifest().created_by, "hanimcap 0.1.0 import");
  ASSERT_EQ(reader.cameras().size(), 2u);
  EXPECT_EQ(reader.cameras()[1].name, "cam1");
  EXPECT_EQ(reader.cameras()[1].device, late);
  EXPECT_EQ(reader.num_frames(1), 8u);
  EXPECT_EQ(reader.ReadFrame(1, 0).t_ns, 1'700'000'000);
  EXPECT_TRUE(reader.damage().empty());

  r = Hanimcap("detect " + both.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::is_regular_file(both / "tags.jsonl"));

  // Measured (desk2's two cameras see the legs poorly, hence the tens of mm): the original 29.0 mm;
  // imported from the AVI and MP4 32.6 mm (their MJPEG and MPEG-4 loss on top of the render's JPEG
  // q90); with cam1 started 2 frames late and its offset 39.3 mm (2 frames from one camera only),
  // without the offset 191.5 mm (every cam1 frame paired with the wrong cam0 frame).
  const double original = SolveAndScore(original_);
  const double imported = SolveAndScore(both);
  const double with_offset = SolveAndScore(offset);
  const double without_offset = SolveAndScore(unshifted);
  std::printf("MPJPE: original %.1f mm, imported %.1f mm, late start %.1f mm with its offset, %.1f mm without\n",
              original, imported, with_offset, without_offset);
  EXPECT_LT(imported, original + 5);
  EXPECT_LT(with_offset, original + 20);
  EXPECT_GT(without_offset, 3 * with_offset);
}

using ImportCliErrors = test_util::TempDirTest;

TEST_F(ImportCliErrors, BadCommandLinesAndFilesGetAMessage) {
  const std::string a = (dir_ / "cam0.avi").string();
  {
    cv::VideoWriter w(a, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), kFps, {64, 48}, false);
    ASSERT_TRUE(w.isOpened());
    for (int k = 0; k < 3; ++k) w.write(cv::Mat(48, 64, CV_8UC1, cv::Scalar(40 * k)));
  }
  const std::string out = (dir_ / "s").string();
  auto r = Hanimcap("import " + a + " " + a + " --name left --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("1 --name for 2 video file(s)"), std::string::npos) << r.output;
  r = Hanimcap("import " + a + " --offset 0 --offset 1 --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("2 --offset for 1 video file(s)"), std::string::npos) << r.output;
  r = Hanimcap("import " + a + " " + a + " --name x --name x --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("camera names must be non-empty and unique"), std::string::npos) << r.output;
  r = Hanimcap("import " + (dir_ / "none.mp4").string() + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("none.mp4 not found"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));

  // A negative offset reads as a number; an existing session is never overwritten.
  r = Hanimcap("import " + a + " --name left --offset -0.5 --quiet --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "");
  EXPECT_EQ(capture::SessionReader(out).ReadFrame(0, 0).t_ns, -500'000'000);
  r = Hanimcap("import " + a + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("already holds a session"), std::string::npos) << r.output;
  EXPECT_EQ(capture::SessionReader(out).cameras()[0].name, "left");
}

}  // namespace
}  // namespace hanimcap
