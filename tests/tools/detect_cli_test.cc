// `hanimcap detect` and `hanimcap bench detect` end to end on a small rendered session: the files
// they write, their figures, and their errors.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "bench/detection_bench.h"
#include "calib/rig.h"
#include "capture/session_reader.h"
#include "capture/tag_observation.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;

using test_util::Hanimcap;

class DetectCli : public test_util::TempDirTest {
 protected:
  // Two cameras of the studio rig cropped to their central 640x360 (tags as large as at full size)
  // and 6 frames of walking at 6 fps.
  void SetUp() override {
    TempDirTest::SetUp();
    calib::Rig rig = calib::ReadRig(std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/studio4.yaml");
    rig.cameras.resize(2);
    for (calib::RigCamera& c : rig.cameras) {
      c.camera.width = 640;
      c.camera.height = 360;
      c.camera.intrinsics[2] -= 320;
      c.camera.intrinsics[3] -= 180;
    }
    calib::WriteRig(rig, (dir_ / "rig.yaml").string());
    session_ = dir_ / "walk";
    const auto r =
        Hanimcap("render --motion walk --rig " + (dir_ / "rig.yaml").string() +
                 " --markers default --seconds 1 --fps 6 --drop 0 --seed 5 --quiet --out " + session_.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }

  fs::path session_;
};

TEST_F(DetectCli, WritesTagsAndOverlays) {
  const auto r = Hanimcap("detect " + session_.string() + " --overlay " + (dir_ / "overlay").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("12 frames from 2 cameras"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0 undecodable"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rejected: border"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ms per frame"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos) << "no progress display when not on a terminal";
  EXPECT_FALSE(fs::exists(session_ / "tags.jsonl.tmp"));

  // In the session's order, every frame once; the tags right (a rendered session has the truth).
  capture::SessionReaderOptions ro;
  ro.decode = false;
  capture::SessionReader reader(session_.string(), ro);
  const std::vector<capture::FrameDetections> frames =
      capture::ReadDetections((session_ / "tags.jsonl").string(), {"cam0", "cam1"});
  const auto truth = bench::ReadTruthTags((session_ / "truth" / "tags.jsonl").string(), {"cam0", "cam1"});
  bench::DetectScore score;
  for (const capture::FrameDetections& f : frames) {
    const std::optional<capture::Frame> next = reader.Next();
    ASSERT_TRUE(next);
    EXPECT_EQ(f.camera, next->camera);
    EXPECT_EQ(f.seq, next->seq);
    EXPECT_TRUE(f.decoded);
    std::vector<bench::DetectedTag> reported;
    for (const capture::TagObservation& t : f.tags) reported.push_back({t.id, t.corners});
    bench::ScoreFrame(truth.at({f.camera, f.seq}), reported, &score);
  }
  EXPECT_FALSE(reader.Next());
  ASSERT_EQ(frames.size(), 12u);
  EXPECT_EQ(score.wrong_ids, 0);
  EXPECT_GE(score.visible, 24);
  // Measured: recall 0.68 (49 of 72; plain apriltag finds the same: the misses are 16-18 px tags,
  // below what its quad search at decimation 2 sees) and corner RMS 0.055 px (noise 1.5 DN, JPEG 90).
  EXPECT_GE(score.recall(), 0.6);
  EXPECT_LT(score.corner_rms_px(), 0.2);

  for (const char* camera : {"cam0", "cam1"}) {
    SCOPED_TRACE(camera);
    const fs::path png = dir_ / "overlay" / (std::string(camera) + "_first.png");
    const cv::Mat first = cv::imread(png.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(first.empty()) << png;
    EXPECT_EQ(first.size(), cv::Size(640, 360));
    int green = 0;  // the quads of the detected tags
    for (int y = 0; y < first.rows; ++y)
      for (int x = 0; x < first.cols; ++x) {
        const cv::Vec3b p = first.at<cv::Vec3b>(y, x);
        green += p[1] > 150 && p[0] < 80 && p[2] < 80;
      }
    EXPECT_GT(green, 100);
    cv::VideoCapture video((dir_ / "overlay" / (std::string(camera) + ".avi")).string(), cv::CAP_OPENCV_MJPEG);
    ASSERT_TRUE(video.isOpened());
    int n = 0;
    cv::Mat image;
    while (video.read(image)) {
      EXPECT_EQ(image.size(), cv::Size(640, 360));
      ++n;
    }
    EXPECT_EQ(n, 6);
  }
}

TEST_F(DetectCli, FullSearchQuietToAnotherFile) {
  const fs::path out = dir_ / "full.jsonl";
  const auto r = Hanimcap("detect " + session_.string() + " --full --quiet --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "");
  EXPECT_FALSE(fs::exists(session_ / "tags.jsonl"));
  const auto frames = capture::ReadDetections(out.string(), {"cam0", "cam1"});
  ASSERT_EQ(frames.size(), 12u);
  for (const capture::FrameDetections& f : frames) {
    EXPECT_TRUE(f.full_search);
    for (const capture::TagObservation& t : f.tags) EXPECT_FALSE(t.tracked);
  }
}

TEST_F(DetectCli, ErrorsExitWithOneClearLine) {
  auto r = Hanimcap("detect " + (dir_ / "nowhere").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find((dir_ / "nowhere").string() + " does not exist"), std::string::npos) << r.output;
  EXPECT_EQ(Hanimcap("detect").exit_code, 2);
  r = Hanimcap("detect " + session_.string() + " --family tag25h9");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("tag36h11, tagStandard41h12"), std::string::npos) << r.output;
  EXPECT_EQ(Hanimcap("detect " + session_.string() + " --fast").exit_code, 2);

  // A run that fails leaves the previous detections as they were.
  std::ofstream(session_ / "tags.jsonl") << "previous\n";
  std::ofstream(dir_ / "file") << "x";
  r = Hanimcap("detect " + session_.string() + " --overlay " + (dir_ / "file" / "sub").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  std::ifstream in(session_ / "tags.jsonl");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "previous");
  EXPECT_FALSE(fs::exists(session_ / "tags.jsonl.tmp"));
}

TEST_F(DetectCli, BenchComparesTheMethods) {
  const auto r = Hanimcap("bench detect " + session_.string() + " --peer-frames 3", /*with_stderr=*/false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  std::map<std::string, nlohmann::json> by_method;
  while (std::getline(lines, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_EQ(j["bench"], "detect");
    for (const char* key : {"frames", "visible", "recall", "wrong_ids", "corner_rms_px", "corner_bias_px", "bias_x_px",
                            "bias_y_px", "ms_per_frame", "by_size", "by_source"})
      EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_EQ(j["by_size"].size(), 7u);
    by_method[j["method"].get<std::string>()] = j;
  }
  ASSERT_EQ(by_method.size(), 5u) << r.output;
  for (const char* ours : {"hanimcap-tracked", "hanimcap-full"}) {
    SCOPED_TRACE(ours);
    const nlohmann::json& j = by_method[ours];
    EXPECT_EQ(j["frames"], 12);
    EXPECT_GE(j["visible"].get<int>(), 24);
    EXPECT_EQ(j["wrong_ids"], 0);
    // Measured on this session: recall 0.68 (as plain apriltag's), corner RMS 0.055 px, bias 0.003 px.
    EXPECT_GE(j["recall"].get<double>(), 0.6);
    EXPECT_LT(j["corner_rms_px"].get<double>(), 0.2);
    EXPECT_LT(j["corner_bias_px"].get<double>(), 0.1);
    EXPECT_GT(j["ms_per_frame"].get<double>(), 0);
  }
  for (const char* peer : {"apriltag", "opencv-aruco-subpix", "opencv-aruco-apriltag"}) {
    SCOPED_TRACE(peer);
    EXPECT_EQ(by_method[peer]["frames"], 3);
    EXPECT_GT(by_method[peer]["ms_per_frame"].get<double>(), 0);
  }
  // apriltag's corners as it reports them: its +0.5 px offset shows as bias (0.5, 0.5).
  EXPECT_NEAR(by_method["apriltag"]["bias_x_px"].get<double>(), 0.5, 0.2);
  EXPECT_NEAR(by_method["apriltag"]["bias_y_px"].get<double>(), 0.5, 0.2);

  const auto t =
      Hanimcap("bench detect " + session_.string() + " --methods hanimcap-full,apriltag --frames 4 --table --quiet",
               /*with_stderr=*/false);
  ASSERT_EQ(t.exit_code, 0) << t.output;
  EXPECT_NE(t.output.find("{\"bench\":\"detect\",\"method\":\"hanimcap-full\",\"frames\":4,"), std::string::npos)
      << t.output;
  EXPECT_NE(t.output.find("\"method\":\"apriltag\",\"frames\":4,"), std::string::npos) << t.output;
  EXPECT_NE(t.output.find("ms/frame"), std::string::npos) << "the table on stdout: " << t.output;
  EXPECT_NE(t.output.find("hanimcap-full, wholly visible tags by shortest side:"), std::string::npos) << t.output;
}

TEST_F(DetectCli, BenchErrors) {
  auto r = Hanimcap("bench detect " + session_.string() + " --methods apriltag,vicon");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("vicon"), std::string::npos) << r.output;
  EXPECT_EQ(Hanimcap("bench").exit_code, 2);
  EXPECT_EQ(Hanimcap("bench teleport").exit_code, 2);
  fs::remove(session_ / "truth" / "tags.jsonl");
  r = Hanimcap("bench detect " + session_.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("tags.jsonl is missing"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hanimcap
