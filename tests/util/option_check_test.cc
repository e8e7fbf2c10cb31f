#include "util/option_check.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace hanimcap::util {
namespace {

std::string MessageOf(bool holds, std::string_view field, double value, std::string_view rule) {
  try {
    CheckOption(holds, field, value, rule);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CheckOption, AValueThatHoldsPassesSilently) {
  EXPECT_NO_THROW(CheckOption(true, "TagDetectorOptions::quad_decimate", 1.5, "must be at least 1"));
}

TEST(CheckOption, AValueThatFailsNamesTheFieldTheValueAndTheRule) {
  EXPECT_EQ(MessageOf(false, "TagDetectorOptions::quad_decimate", 0.5, "must be at least 1"),
            "TagDetectorOptions::quad_decimate = 0.5: must be at least 1");
}

TEST(CheckOption, BooleansAndStringsReadAsWords) {
  try {
    CheckOption(false, "SessionCalibrationOptions::world", std::string("cam9"), "must be floor or a camera");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SessionCalibrationOptions::world = cam9: must be floor or a camera");
  }
  try {
    CheckOption(false, "SmoothingOptions::enabled", true, "needs sigma_s > 0");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SmoothingOptions::enabled = true: needs sigma_s > 0");
  }
}

}  // namespace
}  // namespace hanimcap::util
