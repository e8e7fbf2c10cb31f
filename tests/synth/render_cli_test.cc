// `hanimcap render`: 2 s of walking seen by the shipped 4-camera rig written as a complete session
// with its truth, and the command line's errors.
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "calib/rig.h"
#include "capture/session_reader.h"
#include "hanim/builtin_motions.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;

using Result = test_util::CommandResult;
using test_util::Hanimcap;

const std::string kRig = std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/studio4.yaml";
const std::string kMono = std::string(HANIMCAP_SOURCE_DIR) + "/calib/rigs/mono1.yaml";

class RenderCli : public synth_test::ScratchTest {};

// The shipped rig at half its resolution (640x360, the same lenses and poses) and 5 frames per
// second, so that ctest stays quick (SessionTruth renders the rig at full size).
TEST_F(RenderCli, RendersTwoSecondsOfWalkingWithTheStudioRig) {
  calib::Rig rig = calib::ReadRig(kRig);
  for (calib::RigCamera& c : rig.cameras) {
    c.camera.width /= 2;
    c.camera.height /= 2;
    for (double& v : c.camera.intrinsics) v /= 2;
  }
  calib::WriteRig(rig, (dir_ / "studio4-half.yaml").string());
  const auto names = hanim::BuiltinMotionNames();
  const std::string motion = std::find(names.begin(), names.end(), "walk") != names.end() ? "walk" : "wave";
  const fs::path out = dir_ / "walk";
  const Result r = Hanimcap("render --motion " + motion + " --rig " + (dir_ / "studio4-half.yaml").string() +
                            " --markers default --seconds 2 --fps 5 --drop 0 --seed 4 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("10 frames x 4 cameras"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ms per image"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("\r"), std::string::npos) << "no progress display when not on a terminal";

  capture::SessionReader reader(out.string());
  ASSERT_EQ(reader.cameras().size(), 4u);
  for (int c = 0; c < 4; ++c) {
    EXPECT_EQ(reader.num_frames(c), 10u);
    EXPECT_EQ(reader.cameras()[c].format, capture::PixelFormat::kMjpeg);
    EXPECT_EQ(reader.cameras()[c].width, 640);
  }
  EXPECT_TRUE(reader.damage().empty());
  for (const char* f : {"rig.yaml", "markers.yaml", "truth/rig.yaml", "truth/subject.yaml", "truth/markers.yaml",
                        "truth/motion.json", "truth/render.json", "truth/tags.jsonl"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  std::ifstream lines(out / "truth" / "tags.jsonl");
  std::string line;
  int count = 0, seen = 0;
  while (std::getline(lines, line)) {
    ++count;
    const nlohmann::json j = nlohmann::json::parse(line);
    for (const auto& t : j["tags"]) seen += t["visibility"].get<double>() > 0.5;
  }
  EXPECT_EQ(count, 40);
  EXPECT_GT(seen, 40 * 12);  // of the 57 tags each camera sees a good share
  const nlohmann::json render = nlohmann::json::parse(synth_test::Slurp(out / "truth" / "render.json"));
  EXPECT_EQ(render["seed"].get<int>(), 4);
  EXPECT_EQ(render["frames"].get<int>(), 10);
}

TEST_F(RenderCli, RawFramesAndASubjectFile) {
  // A nominal session first: its truth subject is a valid --subject for the next one.
  const Result a = Hanimcap("render --motion hold --rig " + kMono +
                            " --markers default --nominal-subject --seconds 0.1 --fps 10 --raw --quiet --out " +
                            (dir_ / "a").string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_EQ(a.output, "");
  capture::SessionReader reader((dir_ / "a").string());
  EXPECT_EQ(reader.cameras()[0].format, capture::PixelFormat::kGray8);
  const Result b = Hanimcap("render --motion " + (dir_ / "a" / "truth" / "motion.json").string() + " --rig " + kMono +
                            " --markers default --subject " + (dir_ / "a" / "truth" / "subject.yaml").string() +
                            " --quiet --out " + (dir_ / "b").string());
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(synth_test::Slurp(dir_ / "a" / "truth" / "subject.yaml"),
            synth_test::Slurp(dir_ / "b" / "truth" / "subject.yaml"));
}

TEST_F(RenderCli, BadInputGetsOneClearLine) {
  const std::string common = " --rig " + kMono + " --markers default --seconds 0.1 --quiet";
  Result r = Hanimcap("render --motion moonwalk" + common + " --out " + (dir_ / "x").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("moonwalk"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("walk"), std::string::npos) << "names the built-in motions: " << r.output;

  r = Hanimcap("render --motion hold --rig nowhere.yaml --markers default --out " + (dir_ / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("nowhere.yaml"), std::string::npos) << r.output;

  r = Hanimcap("render --motion hold" + common + " --raw --jpeg-quality 50 --out " + (dir_ / "x").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;

  fs::create_directories(dir_ / "taken");
  std::ofstream(dir_ / "taken" / "session.json") << "{}";
  r = Hanimcap("render --motion hold" + common + " --out " + (dir_ / "taken").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("taken"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hanimcap
