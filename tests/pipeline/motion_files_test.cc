// Motion files by extension: each format written and, for BVH and JSON, read back; the extensions
// and namings that do not fit are OptionErrors naming the option.
#include "pipeline/motion_files.h"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "hanim/builtin_motions.h"
#include "hanim/skeleton.h"
#include "pipeline/option_error.h"
#include "tests/test_util.h"

namespace hanimcap::pipeline {
namespace {

class MotionFiles : public test_util::TempDirTest {
 protected:
  // `path` written with `options`: the OptionError's option, or "" when it was written.
  std::string OptionRefused(const std::string& path, const MotionWriteOptions& options = {}) {
    try {
      WriteMotionFile((dir_ / path).string(), body_, nullptr, options);
    } catch (const OptionError& e) {
      return e.option();
    }
    return "";
  }
  const hanim::Body body_{hanim::Skeleton::Build(1)};
};

TEST_F(MotionFiles, EveryFormatIsWrittenAndBvhAndJsonReadBack) {
  const hanim::Motion walk = hanim::WalkMotion(body_.skeleton(), 1, 30);
  for (const char* name : {"m.x3d", "m.wrl", "m.bvh", "m.json"}) {
    WriteMotionFile((dir_ / name).string(), body_, &walk, {});
    EXPECT_GT(std::filesystem::file_size(dir_ / name), 1000u) << name;
  }
  for (const char* name : {"m.bvh", "m.json"}) {
    const hanim::Motion back = ReadMotionFile((dir_ / name).string());
    EXPECT_EQ(back.num_frames(), walk.num_frames()) << name;
    EXPECT_EQ(back.loa, 1) << name;
  }
}

TEST_F(MotionFiles, AnExtensionOrNamingThatDoesNotFitIsTheCallersToChange) {
  EXPECT_EQ(OptionRefused("m.txt"), "out");
  MotionWriteOptions h11;
  h11.naming = hanim::Naming::kHAnim11;
  EXPECT_EQ(OptionRefused("m.x3d", h11), "out");
  MotionWriteOptions h20;
  h20.naming = hanim::Naming::kHAnim20;
  EXPECT_EQ(OptionRefused("m.wrl", h20), "out");
  EXPECT_EQ(OptionRefused("m.json", h20), "out");
  EXPECT_EQ(OptionRefused("m.bvh", h20), "");
  EXPECT_THROW(ReadMotionFile((dir_ / "m.x3d").string()), OptionError);
  EXPECT_EQ(ParseNaming("2.0"), hanim::Naming::kHAnim20);
  EXPECT_EQ(ParseNaming(""), std::nullopt);
  try {
    ParseNaming("3.0");
    FAIL() << "no throw";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.option(), "hanim");
    EXPECT_STREQ(e.what(), "--hanim: '3.0' is neither 1.1 nor 2.0");
  }
}

}  // namespace
}  // namespace hanimcap::pipeline
