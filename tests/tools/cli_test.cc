// The hanimcap command line: exit codes, messages, and the files each command writes.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace hanimcap {
namespace {

namespace fs = std::filesystem;

using Result = test_util::CommandResult;
using test_util::Hanimcap;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Cli : public test_util::TempDirTest {};

TEST_F(Cli, HelpOnEverySubcommand) {
  for (const char* sub : {"", "skeleton", "convert", "validate", "demo", "info", "extract", "render", "detect", "bench",
                          "bench detect", "board", "rig", "rig convert", "render-board", "eval-rig", "calibrate"}) {
    const Result r = Hanimcap(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub;
  }
}

TEST_F(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(Hanimcap("").exit_code, 2);
  EXPECT_EQ(Hanimcap("no-such-command").exit_code, 2);
  EXPECT_EQ(Hanimcap("skeleton").exit_code, 2);  // --out is required
  EXPECT_EQ(Hanimcap("skeleton --loa 7 --out " + (dir_ / "a.x3d").string()).exit_code, 2);
  const Result ext = Hanimcap("skeleton --out " + (dir_ / "a.obj").string());
  EXPECT_EQ(ext.exit_code, 2);
  EXPECT_NE(ext.output.find("use .x3d, .wrl, .bvh or .json"), std::string::npos) << ext.output;
  EXPECT_EQ(Hanimcap("skeleton --hanim 1.1 --out " + (dir_ / "a.x3d").string()).exit_code, 2);
  EXPECT_FALSE(fs::exists(dir_ / "a.x3d"));
}

TEST_F(Cli, RuntimeErrorsExitOneWithTheCause) {
  const fs::path bad = dir_ / "bad.bvh";
  std::ofstream(bad) << "HIERARCHY\nROOT HumanoidRoot\n{\n  OFFSET 0 0\n";
  const Result r = Hanimcap("convert " + bad.string() + " --out " + (dir_ / "out.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(bad.string() + ":4:"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out.json"));
}

TEST_F(Cli, SkeletonWritesEveryFormat) {
  for (const char* ext : {"x3d", "wrl", "bvh", "json"}) {
    const fs::path out = dir_ / (std::string("loa2.") + ext);
    const Result r = Hanimcap("skeleton --loa 2 --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("71 joints, 89 sites"), std::string::npos) << r.output;
    EXPECT_GT(fs::file_size(out), 1000u) << out;
  }
  EXPECT_NE(Slurp(dir_ / "loa2.x3d").find("l_talocrural"), std::string::npos);
  EXPECT_NE(Slurp(dir_ / "loa2.bvh").find("l_ankle"), std::string::npos);
  ASSERT_EQ(Hanimcap("skeleton --hanim 2.0 --out " + (dir_ / "two.bvh").string()).exit_code, 0);
  EXPECT_NE(Slurp(dir_ / "two.bvh").find("l_talocrural"), std::string::npos);
}

TEST_F(Cli, ConvertRoundTripsThroughBvhAndJson) {
  ASSERT_EQ(Hanimcap("demo --motion rom --seconds 2 --out " + dir_.string()).exit_code, 0);
  const Result r = Hanimcap("convert " + (dir_ / "rom.json").string() + " --out " + (dir_ / "a.bvh").string() +
                            " --out " + (dir_ / "a.x3d").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(
      Hanimcap("convert " + (dir_ / "a.bvh").string() + " --order XYZ --out " + (dir_ / "b.json").string()).exit_code,
      0);
  EXPECT_NE(Slurp(dir_ / "b.json").find("\"loa\":1"), std::string::npos);
  EXPECT_EQ(
      Hanimcap("convert " + (dir_ / "a.bvh").string() + " --order XXY --out " + (dir_ / "c.json").string()).exit_code,
      2);
}

TEST_F(Cli, DemoSaysWhereItWrote) {
  const Result r = Hanimcap("demo --out " + dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"hanim-loa1.x3d", "wave.x3d", "wave.wrl", "wave.bvh", "wave.json"}) {
    EXPECT_TRUE(fs::exists(dir_ / f)) << f;
    EXPECT_NE(r.output.find((dir_ / f).string()), std::string::npos) << f;
  }
}

TEST_F(Cli, ValidateReportsTheErrata) {
  const Result annex = Hanimcap("validate --table annex");
  EXPECT_EQ(annex.exit_code, 0);
  EXPECT_NE(annex.output.find("l_olecranon"), std::string::npos);
  EXPECT_NE(annex.output.find("waist_preferred_post"), std::string::npos);
  const Result fixed = Hanimcap("validate --table corrected");
  EXPECT_NE(fixed.output.find("0 issue(s)"), std::string::npos) << fixed.output;
}

}  // namespace
}  // namespace hanimcap
