// CheckTagCode against rendered tags whose ids and corners are known: the orientation
// of apriltag's corner order, wrong ids and rotations, tagStandard41h12, the cost.
#include "capture/tag_code.h"

#include <chrono>
#include <cstdio>
#include <stdexcept>

#include <gtest/gtest.h>

#include "capture/corner_refine.h"
#include "tests/capture/tag_test_util.h"

namespace hanimcap {
namespace {

using capture::CheckTagCode;
using capture::CodeCheck;
using Corners = std::array<Eigen::Vector2d, 4>;

const tag_test::RenderedFrame& FrontFrame() {
  static const tag_test::RenderedFrame frame =
      tag_test::Render(tag_test::FrontCamera(), {tag_test::MotionPose("walk", 0)});
  return frame;
}

bool WellVisible(const tag_test::TrueTag& t) { return t.visibility >= 0.9 && t.shortest_side >= 16; }

Corners Rotated(const Corners& c, int by) {
  Corners r;
  for (int k = 0; k < 4; ++k) r[k] = c[(k + by) % 4];
  return r;
}

// Reads every well visible tag of `frame` at its true corners as `family`: the true id with at most
// `max_true_bits` wrong (and at least `min_exact` tags without error), every other order of the
// corners (rotations, mirror images) and other ids with at least `min_wrong_bits` wrong.
void ExpectReadsTrueIdOnly(const tag_test::RenderedFrame& frame, const std::string& family, int other_ids,
                           int max_true_bits, int min_exact, int min_wrong_bits) {
  int tested = 0, exact = 0, fewest_wrong = 99, most_true = 0;
  double weakest = 1e9;
  for (const tag_test::TrueTag& t : frame.truth) {
    if (!WellVisible(t)) continue;
    ++tested;
    const CodeCheck check = CheckTagCode(frame.gray, t.corners, family, t.id);
    EXPECT_LE(check.hamming, max_true_bits) << family << " " << t.id;
    exact += check.hamming == 0;
    most_true = std::max(most_true, check.hamming);
    weakest = std::min(weakest, check.margin);
    for (int by = 1; by < 4; ++by) {
      const int bits = CheckTagCode(frame.gray, Rotated(t.corners, by), family, t.id).hamming;
      EXPECT_GE(bits, min_wrong_bits) << family << " " << t.id << " rotated by " << by;
      fewest_wrong = std::min(fewest_wrong, bits);
    }
    const Corners mirrored = {t.corners[1], t.corners[0], t.corners[3], t.corners[2]};
    const int mirror_bits = CheckTagCode(frame.gray, mirrored, family, t.id).hamming;
    EXPECT_GE(mirror_bits, min_wrong_bits) << family << " " << t.id << " mirrored";
    fewest_wrong = std::min(fewest_wrong, mirror_bits);
    for (int other = 0; other < other_ids; ++other) {
      if (other == t.id) continue;
      const int bits = CheckTagCode(frame.gray, t.corners, family, other).hamming;
      EXPECT_GE(bits, min_wrong_bits) << family << " " << t.id << " read as " << other;
      fewest_wrong = std::min(fewest_wrong, bits);
    }
  }
  std::printf(
      "%s: %d tags, %d read exactly (worst %d bits wrong), weakest true margin %.1f DN, fewest wrong bits otherwise "
      "%d\n",
      family.c_str(), tested, exact, most_true, weakest, fewest_wrong);
  EXPECT_GE(tested, 8);
  EXPECT_GE(exact, min_exact);
  EXPECT_GT(weakest, 20);
}

TEST(TagCode, ReadsTag36h11AtTrueCornersInApriltagOrder) {
  // tag36h11 codes are >= 11 bits apart, rotations included. Measured (q90, 17-47 px): all 13
  // true ids read with 0 bits wrong, weakest margin 39 DN; any other id or corner order >= 11 bits
  // wrong. This fixes the orientation: p0 = (-1,-1) is the printed tag's bottom-left cell corner.
  ExpectReadsTrueIdOnly(FrontFrame(), "tag36h11", 60, 0, 8, 8);
}

TEST(TagCode, ReadsTagStandard41h12) {
  // 12 bits apart; the data bits lie inside and outside the (reversed) border, so the printed
  // square is 1.8 times the black square (36h11: 1.25) and the default marker set, spaced for
  // 36h11, lets neighbouring cards cover some tags' outer data ring (visibility counts only the
  // black square). Measured: 8 of 12 read exactly, the 4 covered ones with 3-5 bits wrong, weakest
  // margin 35 DN; any other id or corner order >= 8 bits wrong.
  const tag_test::RenderedFrame frame = tag_test::Render(tag_test::FrontCamera(), {tag_test::MotionPose("walk", 0)},
                                                         tag_test::RenderSettings{.family = "tagStandard41h12"});
  ExpectReadsTrueIdOnly(frame, "tagStandard41h12", 60, 5, 8, 8);
}

TEST(TagCode, ReadsAtRefinedCorners) {
  // The tracker's use: the code read at refined corners (started 1 px off).
  const tag_test::RenderedFrame& f = FrontFrame();
  int tested = 0;
  for (const tag_test::TrueTag& t : f.truth) {
    if (!WellVisible(t)) continue;
    Corners start = t.corners;
    for (Eigen::Vector2d& c : start) c += Eigen::Vector2d(0.7, 0.6);
    const capture::CornerRefinement r = capture::RefineTagCorners(f.gray, start);
    if (!r.ok) continue;
    EXPECT_EQ(CheckTagCode(f.gray, r.corners, "tag36h11", t.id).hamming, 0) << t.id;
    ++tested;
  }
  EXPECT_GE(tested, 8);
}

TEST(TagCode, UnreadableAndBadArguments) {
  const tag_test::RenderedFrame& f = FrontFrame();
  const Corners off_image = {Eigen::Vector2d(-30, 40), Eigen::Vector2d(10, 40), Eigen::Vector2d(10, 0),
                             Eigen::Vector2d(-30, 0)};
  EXPECT_EQ(CheckTagCode(f.gray, off_image, "tag36h11", 0).hamming, 99);
  const cv::Mat blank(f.gray.size(), CV_8UC1, cv::Scalar(128));
  const Corners square = {Eigen::Vector2d(100, 140), Eigen::Vector2d(140, 140), Eigen::Vector2d(140, 100),
                          Eigen::Vector2d(100, 100)};
  EXPECT_EQ(CheckTagCode(blank, square, "tag36h11", 0).hamming, 99);  // no contrast
  EXPECT_THROW(CheckTagCode(f.gray, square, "tag99h1", 0), std::invalid_argument);
  EXPECT_THROW(CheckTagCode(f.gray, square, "tag36h11", 587), std::invalid_argument);  // 587 codes: 0-586
  EXPECT_THROW(CheckTagCode(f.gray, square, "tag36h11", -1), std::invalid_argument);
}

TEST(TagCode, CostPerCheck) {
  // Timing, reported not asserted (sanitizer builds are 5-10x slower). Measured in Release: 1.9 us.
  const tag_test::RenderedFrame& f = FrontFrame();
  std::vector<const tag_test::TrueTag*> tags;
  for (const tag_test::TrueTag& t : f.truth) {
    if (WellVisible(t)) tags.push_back(&t);
  }
  ASSERT_FALSE(tags.empty());
  const int repeats = 500;
  int right = 0;
  const auto begin = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    for (const tag_test::TrueTag* t : tags) right += CheckTagCode(f.gray, t->corners, "tag36h11", t->id).hamming == 0;
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - begin).count();
  std::printf("CheckTagCode: %.2f us per check\n", us / (repeats * tags.size()));
  EXPECT_EQ(right, repeats * static_cast<int>(tags.size()));
}

}  // namespace
}  // namespace hanimcap
