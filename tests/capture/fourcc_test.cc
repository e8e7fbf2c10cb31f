// The four characters of pixel format codes, as the messages and device listings print them.
#include "capture/fourcc.h"

#include <linux/videodev2.h>

#include <gtest/gtest.h>

namespace hanimcap::capture {
namespace {

TEST(FourccName, SpellsTheCodesFourBytesLowestFirst) {
  EXPECT_EQ(FourccName(V4L2_PIX_FMT_MJPEG), "MJPG");
  EXPECT_EQ(FourccName(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(FourccName(V4L2_PIX_FMT_GREY), "GREY");
}

TEST(OpenCvFourccName, ReadsTheCodeFromOpenCvsDouble) {
  EXPECT_EQ(OpenCvFourccName(static_cast<double>(V4L2_PIX_FMT_MJPEG)), "MJPG");
  EXPECT_EQ(OpenCvFourccName(static_cast<double>(v4l2_fourcc('a', 'v', 'c', '1'))), "avc1");
}

TEST(OpenCvFourccName, ShowsUnprintableBytesAsQuestionMarksAndZeroAsUnknown) {
  EXPECT_EQ(OpenCvFourccName(static_cast<double>(v4l2_fourcc('H', '2', '6', 1))), "H26?");
  EXPECT_EQ(OpenCvFourccName(0.0), "unknown");
}

}  // namespace
}  // namespace hanimcap::capture
