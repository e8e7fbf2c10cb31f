// hanimcap info and hanimcap extract on small sessions: exit codes, what they print and write.
#include <sys/wait.h>

#include <cstdio>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/session_writer.h"
#include "tests/capture/session_test_util.h"

namespace hanimcap::capture {
namespace {

using namespace capture::testing;

using Result = test_util::CommandResult;
using test_util::Hanimcap;

bool Has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class CaptureCli : public TempDirTest {
 protected:
  // cam0: raw 40x30, seq 0 1 2 4 5 (one dropped); cam1: MJPEG 64x48, seq 0-4.
  void SetUp() override {
    TempDirTest::SetUp();
    session_ = (dir_ / "s").string();
    const SessionManifest m =
        Manifest({Camera("cam0", 40, 30, PixelFormat::kGray8), Camera("cam1", 64, 48, PixelFormat::kMjpeg)});
    SessionWriter w(session_, m);
    for (uint64_t seq : {0, 1, 2, 4, 5}) ASSERT_TRUE(w.Append(0, MakeFrame(0, seq, m.cameras[0].info)));
    for (uint64_t seq = 0; seq < 5; ++seq) ASSERT_TRUE(w.Append(1, MakeFrame(1, seq, m.cameras[1].info)));
    ASSERT_TRUE(w.Close());
  }
  std::string session_;
};

TEST_F(CaptureCli, InfoText) {
  const Result r = Hanimcap("info " + session_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Has(r.output, "cam0  40x30 GREY  30 fps")) << r.output;
  EXPECT_TRUE(Has(r.output, "cam1  64x48 MJPG")) << r.output;
  EXPECT_TRUE(Has(r.output, "frames 5  seq 0-5")) << r.output;
  EXPECT_TRUE(Has(r.output, "gaps: 1, 1 frame(s) missing: after seq 2 (1 missing)")) << r.output;
  EXPECT_TRUE(Has(r.output, "gaps: none")) << r.output;
  EXPECT_TRUE(Has(r.output, "interval: mean")) << r.output;
  EXPECT_TRUE(Has(r.output, "damage: none")) << r.output;
}

TEST_F(CaptureCli, InfoJson) {
  const Result r = Hanimcap("info --json " + session_, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["format"], "hanimcap-session");
  ASSERT_EQ(j["cameras"].size(), 2u);
  const auto& cam0 = j["cameras"][0];
  EXPECT_EQ(cam0["name"], "cam0");
  EXPECT_EQ(cam0["frames"], 5);
  EXPECT_EQ(cam0["missing_frames"], 1);
  ASSERT_EQ(cam0["gaps"].size(), 1u);
  EXPECT_EQ(cam0["gaps"][0]["after_seq"], 2);
  EXPECT_EQ(cam0["gaps"][0]["next_seq"], 4);
  // seq 0 1 2 4 5 on a 33.333333 ms clock: intervals 1, 1, 2, 1 frames.
  EXPECT_NEAR(cam0["interval_ms"]["max"].get<double>(), 66.666666, 1e-6);
  EXPECT_NEAR(cam0["interval_ms"]["min"].get<double>(), 33.333333, 1e-6);
  EXPECT_NEAR(cam0["duration_s"].get<double>(), 5 * 0.033333333, 1e-9);
  EXPECT_EQ(j["cameras"][1]["pixel_format"], "MJPG");
  EXPECT_EQ(j["cameras"][1]["frames"], 5);
  EXPECT_TRUE(j["damage"].empty());
}

TEST_F(CaptureCli, InfoReportsDamage) {
  const fs::path file = dir_ / "s" / "cam1.frames";
  fs::resize_file(file, fs::file_size(file) - 10);
  const Result r = Hanimcap("info " + session_);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Has(r.output, "damage: 1 problem(s)")) << r.output;
  EXPECT_TRUE(Has(r.output, "cam1.frames offset ")) << r.output;
  EXPECT_TRUE(Has(r.output, "torn last record (seq 4)")) << r.output;
  const Result j = Hanimcap("info --json " + session_, false);
  EXPECT_EQ(nlohmann::json::parse(j.output)["damage"][0]["camera"], "cam1");
}

TEST_F(CaptureCli, InfoDecodeListsUndecodableFrames) {
  const fs::path bad = dir_ / "bad";
  const SessionManifest m = Manifest({Camera("cam0", 64, 48, PixelFormat::kMjpeg)});
  {
    SessionWriter w(bad.string(), m);
    Frame f = MakeFrame(0, 0, m.cameras[0].info);
    f.data.resize(100);
    ASSERT_TRUE(w.Append(0, f));
  }
  const Result r = Hanimcap("info --decode " + bad.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Has(r.output, "decode failures: 1")) << r.output;
  EXPECT_TRUE(Has(r.output, "cam0 frame 0 (seq 0): ")) << r.output;
}

TEST_F(CaptureCli, InfoErrors) {
  Result r = Hanimcap("info " + (dir_ / "nothing").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Has(r.output, "does not exist")) << r.output;
  r = Hanimcap("info");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = Hanimcap("info " + session_ + " --bogus");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  fs::remove(dir_ / "s" / "session.json");
  r = Hanimcap("info " + session_);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Has(r.output, "session.json: missing")) << r.output;
}

TEST_F(CaptureCli, ExtractWritesDecodedPngs) {
  const fs::path out = dir_ / "png";
  Result r = Hanimcap("extract " + session_ + " --camera cam0 --frames 1-3 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Has(r.output, "wrote 3 PNG file(s) of camera cam0, frames 1-3, to " + out.string())) << r.output;
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(out)) ++files;
  EXPECT_EQ(files, 3u);
  const uint64_t seqs[] = {1, 2, 4};  // frame indices 1-3 of cam0
  for (int i = 1; i <= 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "cam0_%06d.png", i);
    const cv::Mat png = cv::imread((out / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << name;
    EXPECT_EQ(png.type(), CV_8UC1);
    EXPECT_EQ(MaxAbsDiff(png, Pattern(0, seqs[i - 1], 40, 30)), 0) << name;  // raw frames: exact
  }

  // By index, one frame, an MJPEG camera: the PNG holds the decoded JPEG.
  r = Hanimcap("extract " + session_ + " --camera 1 --frames 4 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat png = cv::imread((out / "cam1_000004.png").string(), cv::IMREAD_UNCHANGED);
  const Frame f = MakeFrame(1, 4, Camera("cam1", 64, 48, PixelFormat::kMjpeg).info);
  EXPECT_EQ(MaxAbsDiff(png, cv::imdecode(f.data, cv::IMREAD_GRAYSCALE)), 0);
}

TEST_F(CaptureCli, ExtractErrors) {
  const std::string out = " --out " + (dir_ / "png").string();
  Result r = Hanimcap("extract " + session_ + " --camera cam0 --frames 3-5" + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r.output, "camera cam0 has 5 frames (0-4)")) << r.output;
  r = Hanimcap("extract " + session_ + " --camera cam7 --frames 0-1" + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r.output, "no such camera (the session has 0 cam0, 1 cam1)")) << r.output;
  r = Hanimcap("extract " + session_ + " --camera 2 --frames 0-1" + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const char* bad : {"a-b", "3-1", "-2", "1-", ""}) {
    r = Hanimcap("extract " + session_ + " --camera cam0 --frames '" + bad + "'" + out);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
  }
  r = Hanimcap("extract " + session_ + " --frames 0-1" + out);  // --camera missing
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = Hanimcap("extract " + (dir_ / "nothing").string() + " --camera 0 --frames 0-1" + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Has(r.output, "does not exist")) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "png"));  // nothing written on a failure before the first frame
}

TEST_F(CaptureCli, Help) {
  for (const char* sub : {"info", "extract"}) {
    const Result r = Hanimcap(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_TRUE(Has(r.output, "Usage")) << sub;
  }
}

}  // namespace
}  // namespace hanimcap::capture
