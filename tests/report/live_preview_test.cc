// The live preview drawn over the bundled recording walk3's frames: the detected and solved tags and
// the skeleton over each camera's image.
#include "report/live_preview.h"

#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "capture/gray_decoder.h"
#include "tests/walk3_frames.h"

namespace hanimcap::report {
namespace {

using test_util::ReadWalk3;
using test_util::TruthRig;
using test_util::TruthSubject;
using test_util::Walk3Frames;

TEST(LivePreview, DrawsTagsAndSkeletonOnEachCamerasImage) {
  const Walk3Frames r = ReadWalk3(0.2);
  pipeline::LiveSolver live(TruthRig(), TruthSubject(), r.cameras);
  std::vector<cv::Mat> before = DrawLivePreview(live);
  ASSERT_EQ(before.size(), 3u);
  for (const cv::Mat& m : before) EXPECT_EQ(m.size(), cv::Size(1280, 720));
  EXPECT_THROW(live.Push(3, r.frames[0][0]), std::out_of_range);
  constexpr size_t kFrame = 5;
  for (int c = 0; c < 3; ++c) live.Push(c, r.frames[c][kFrame]);
  const solve::MotionSolution s = live.Finish();
  ASSERT_EQ(s.frames.size(), 1u);
  EXPECT_EQ(s.frames[0].status, solve::FrameStatus::kInitialised);
  const std::vector<cv::Mat> preview = DrawLivePreview(live);
  ASSERT_EQ(preview.size(), 3u);
  capture::GrayDecoder decoder;
  for (int c = 0; c < 3; ++c) {
    const cv::Mat& image = preview[c];
    ASSERT_EQ(image.size(), cv::Size(1280, 720));
    ASSERT_EQ(image.type(), CV_8UC3);
    cv::Mat gray, plain, diff;
    std::string error;
    const capture::Frame& f = r.frames[c][kFrame];
    ASSERT_TRUE(decoder.Decode(f.data.data(), f.data.size(), r.cameras[c].format, 1280, 720, &gray, &error)) << error;
    cv::cvtColor(gray, plain, cv::COLOR_GRAY2BGR);
    cv::absdiff(image, plain, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    // The overlay colours over the gray image (where R = G = B), anti-aliased edges included: the
    // solved tags magenta, the skeleton yellow. The detected tags' green lies under the magenta of
    // the solved tags, 0.13 px away: none is left to count (measured 0 px).
    std::vector<cv::Mat> bgr;
    cv::split(image, bgr);
    cv::Mat b, g, rr;
    bgr[0].convertTo(b, CV_32S);
    bgr[1].convertTo(g, CV_32S);
    bgr[2].convertTo(rr, CV_32S);
    auto count = [](const cv::Mat& excess) { return cv::countNonZero(excess > 60); };
    const cv::Mat magenta_excess = cv::min(b, rr) - g, yellow_excess = cv::min(g, rr) - b;
    const int changed = cv::countNonZero(diff), magenta = count(magenta_excess), yellow = count(yellow_excess);
    // Measured 19000-21000 changed, 2950-3070 magenta, 5000-5900 yellow.
    std::printf("cam%d: %d pixels changed; %d magenta, %d yellow\n", c, changed, magenta, yellow);
    EXPECT_GT(changed, 10000) << c;
    EXPECT_GT(magenta, 1000) << c;
    EXPECT_GT(yellow, 2000) << c;
  }
}

TEST(LivePreview, MosaicPutsUpToThreeCamerasInARowAndMoreInTwoRows) {
  const cv::Mat red(720, 1280, CV_8UC3, cv::Scalar(0, 0, 255)), gray(720, 1280, CV_8UC1, cv::Scalar(100));
  // Three: one row of 1600 / 3 = 533 px tiles, 533 * 720 / 1280 = 299 px high.
  EXPECT_EQ(PreviewMosaic({red, red, red}).size(), cv::Size(3 * 533, 299));
  // Four: two rows of two 640 px tiles (at most 640 wide), 360 px high; a gray image in colour.
  const cv::Mat four = PreviewMosaic({red, red, red, gray});
  ASSERT_EQ(four.size(), cv::Size(1280, 720));
  EXPECT_EQ(four.at<cv::Vec3b>(100, 100), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(four.at<cv::Vec3b>(500, 900), cv::Vec3b(100, 100, 100));
  EXPECT_TRUE(PreviewMosaic({}).empty());
}

}  // namespace
}  // namespace hanimcap::report
