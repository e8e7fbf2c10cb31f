// RefineTagCorners against rendered truth: accuracy from perturbed starting corners,
// the refusals, the covariance's calibration and the cost per tag.
#include "capture/corner_refine.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tests/capture/tag_test_util.h"
#include "tests/option_check_util.h"

namespace hanimcap {
namespace {

using capture::CornerRefinement;
using capture::CornerRefineOptions;
using capture::RefineTagCorners;
using Corners = std::array<Eigen::Vector2d, 4>;

// A camera close to the chest: tags of about 25-130 px (FrontCamera's are 17-47 px).
calib::RigCamera NearCamera() { return tag_test::Camera(1280, 720, 1000, {0.25, 1.25, 1.0}, {0, 1.05, 0}); }

// Three frames (rest pose, two walk frames) per camera and settings, rendered once (~35 ms each).
const std::vector<tag_test::RenderedFrame>& Frames(bool near, const tag_test::RenderSettings& settings) {
  static std::map<std::tuple<bool, double, int>, std::vector<tag_test::RenderedFrame>> cache;
  std::vector<tag_test::RenderedFrame>& frames = cache[{near, settings.read_noise, settings.jpeg_quality}];
  if (frames.empty()) {
    tag_test::Scene scene(near ? NearCamera() : tag_test::FrontCamera(), settings);
    for (int i : {0, 20, 45}) frames.push_back(scene.Render({tag_test::MotionPose("walk", i)}));
  }
  return frames;
}

const tag_test::RenderSettings kClean{0, 0, 1};    // noise-free, uncompressed
const tag_test::RenderSettings kWebcam{2, 90, 1};  // read noise 2 DN, JPEG quality 90
const tag_test::RenderSettings kRawNoise{2, 0, 1};

bool WellVisible(const tag_test::TrueTag& t) { return t.visibility >= 0.9 && t.shortest_side >= 16; }

struct Stats {
  int tags = 0, refused = 0, corners = 0;
  double sum_sq = 0, sum_x = 0, sum_y = 0, worst = 0;
  double mahalanobis = 0;  // sum of err^T cov^-1 err

  void Add(const tag_test::TrueTag& t, const CornerRefinement& r) {
    ++tags;
    if (!r.ok) {
      ++refused;
      return;
    }
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d e = r.corners[k] - t.corners[k];
      sum_sq += e.squaredNorm();
      sum_x += e.x();
      sum_y += e.y();
      worst = std::max(worst, e.norm());
      mahalanobis += e.dot(r.corner_cov[k].inverse() * e);
      ++corners;
    }
  }
  double Rms() const { return std::sqrt(sum_sq / corners); }  // of the 2-D error
  double BiasX() const { return sum_x / corners; }
  double BiasY() const { return sum_y / corners; }
  double MeanMahalanobis() const { return mahalanobis / corners; }
  void Print(const char* what) const {
    std::printf(
        "%s: %d refinements, %d refused; corner RMS %.4f px, bias (%.4f, %.4f), worst %.3f, mean e'C^-1e %.2f\n", what,
        tags, refused, Rms(), BiasX(), BiasY(), worst, MeanMahalanobis());
  }
};

// Every well visible tag refined from its true corners each moved by up to `offset_px` in a random
// direction, four draws per tag.
Stats RefinePerturbed(const std::vector<tag_test::RenderedFrame>& frames, double offset_px,
                      const CornerRefineOptions& options) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), unit(0, 1);
  Stats stats;
  for (const tag_test::RenderedFrame& f : frames) {
    for (const tag_test::TrueTag& t : f.truth) {
      if (!WellVisible(t)) continue;
      for (int draw = 0; draw < 4; ++draw) {
        Corners start = t.corners;
        for (Eigen::Vector2d& c : start) {
          const double a = angle(rng), d = offset_px * std::sqrt(unit(rng));
          c += d * Eigen::Vector2d(std::cos(a), std::sin(a));
        }
        stats.Add(t, RefineTagCorners(f.gray, start, options));
      }
    }
  }
  return stats;
}

// The accuracy every set must reach: the RMS bound given, at most max_refused of the tags refused,
// and a bias below 0.02 px on each axis (the measured figures are in each test). Refusals among
// well visible tags are tags whose refinement window leaves the image (a corner within ~4 px of the
// border) or whose white margin is hidden on one side: 6 of 116 refinements in the front frames,
// none near.
void ExpectWithin(const Stats& s, double max_rms, double max_refused = 0.08) {
  ASSERT_GT(s.corners, 100);
  EXPECT_LE(s.refused, max_refused * s.tags);
  EXPECT_LE(s.Rms(), max_rms);
  EXPECT_LE(std::abs(s.BiasX()), 0.02);
  EXPECT_LE(std::abs(s.BiasY()), 0.02);
}

TEST(CornerRefine, NoiseFreeUncompressedWithinFiveHundredths) {
  // Measured: front (17-47 px) RMS 0.027 px, bias (-0.0002, -0.0010), worst 0.12;
  // near (25-130 px) RMS 0.006 px, bias below 0.0003, worst 0.015.
  for (bool near : {false, true}) {
    const Stats s = RefinePerturbed(Frames(near, kClean), 1.0, {});
    s.Print(near ? "noise-free near" : "noise-free front");
    ExpectWithin(s, 0.05);
  }
}

TEST(CornerRefine, NoiseAndJpegWithinATenth) {
  // Measured: front RMS 0.042 px, bias (-0.002, -0.003), worst 0.16; near RMS 0.023 px, worst 0.05.
  for (bool near : {false, true}) {
    const Stats s = RefinePerturbed(Frames(near, kWebcam), 1.0, {});
    s.Print(near ? "q90 near" : "q90 front");
    ExpectWithin(s, 0.10);
  }
}

TEST(CornerRefine, ThreePixelsOffWithWiderSearch) {
  // The tracker's predictions: corners up to 3 px off, search_px 3. Measured: the same figures as
  // from 1 px (the coarse search lands on the same edges).
  CornerRefineOptions options;
  options.search_px = 3;
  for (bool near : {false, true}) {
    const Stats s = RefinePerturbed(Frames(near, kWebcam), 3.0, options);
    s.Print(near ? "q90 near, 3 px off" : "q90 front, 3 px off");
    ExpectWithin(s, 0.10);
  }
}

TEST(CornerRefine, CovarianceIsCalibrated) {
  // For a calibrated 2-D covariance the mean of e^T C^-1 e is 2. Measured over 4 sets of ~100 tags:
  // 2.09 and 2.43 with JPEG, 2.37 and 2.21 raw with noise (1.29-2.17 noise-free). The correction
  // for correlated neighbouring crossings is what brings JPEG's near 2.
  for (const tag_test::RenderSettings& settings : {kWebcam, kRawNoise}) {
    for (bool near : {false, true}) {
      const Stats s = RefinePerturbed(Frames(near, settings), 1.0, {});
      s.Print(settings.jpeg_quality ? "q90" : "raw noise");
      EXPECT_GE(s.MeanMahalanobis(), 1.4);
      EXPECT_LE(s.MeanMahalanobis(), 3.0);
    }
  }
}

TEST(CornerRefine, ReversedBorderOfTagStandard41h12) {
  // White ring inside the black one: the edge has the other polarity and 1 cell (1/5 of the tag)
  // on each side. Measured: RMS 0.038 px, bias (0.003, -0.002) over 11 tags; the 12th (id 37,
  // visibility 0.95) has its left side partly hidden by the arm, and is refused by
  // min_contrast_ratio (without it, one of its corners is far off).
  const tag_test::RenderedFrame f = tag_test::Render(tag_test::FrontCamera(), {tag_test::MotionPose("walk", 0)},
                                                     tag_test::RenderSettings{.family = "tagStandard41h12"});
  CornerRefineOptions options;
  options.cells_across = 5;
  const Stats s = RefinePerturbed({f}, 1.0, options);
  s.Print("tagStandard41h12 q90 front");
  ExpectWithin(s, 0.10, 1.0 / 12);
}

TEST(CornerRefine, TagCutByTheImageBorderIsRefused) {
  // The frame cropped through the middle of each well visible tag: its corners on the far side
  // lie outside, and the sides leading to them leave the image.
  const tag_test::RenderedFrame& f = Frames(false, kWebcam)[0];
  int tested = 0;
  for (const tag_test::TrueTag& t : f.truth) {
    if (!WellVisible(t)) continue;
    const int cut =
        static_cast<int>(0.25 * (t.corners[0].x() + t.corners[1].x() + t.corners[2].x() + t.corners[3].x()));
    if (cut < 1 || cut >= f.gray.cols - 1) continue;
    const cv::Mat right = f.gray(cv::Rect(cut, 0, f.gray.cols - cut, f.gray.rows));
    Corners shifted = t.corners;
    for (Eigen::Vector2d& c : shifted) c.x() -= cut;
    EXPECT_FALSE(RefineTagCorners(right, shifted).ok) << "tag " << t.id;
    EXPECT_FALSE(RefineTagCorners(f.gray(cv::Rect(0, 0, cut, f.gray.rows)), t.corners).ok) << "tag " << t.id;
    ++tested;
  }
  EXPECT_GE(tested, 10);  // 13 in this frame
}

TEST(CornerRefine, HalfHiddenTagIsRefused) {
  // An occluder (mid-gray, like skin or cloth) over one half of each well visible tag, its edge
  // along the tag's diagonal-free middle: two sides lose their white margin over half their length
  // and one side vanishes.
  const tag_test::RenderedFrame& f = Frames(true, kWebcam)[0];
  int tested = 0;
  for (const tag_test::TrueTag& t : f.truth) {
    if (!WellVisible(t)) continue;
    cv::Mat hidden = f.gray.clone();
    // The half of the quad between corners 1 and 2 (the far side from the 3-0 side).
    const Eigen::Vector2d m0 = 0.5 * (t.corners[0] + t.corners[1]), m1 = 0.5 * (t.corners[2] + t.corners[3]);
    const Eigen::Vector2d out1 = t.corners[1] + 0.5 * (t.corners[1] - t.corners[0]);
    const Eigen::Vector2d out2 = t.corners[2] + 0.5 * (t.corners[2] - t.corners[3]);
    std::vector<cv::Point> poly;
    for (const Eigen::Vector2d& p : {m0, out1, out2, m1}) poly.emplace_back(cvRound(p.x()), cvRound(p.y()));
    cv::fillConvexPoly(hidden, poly, cv::Scalar(90));
    EXPECT_FALSE(RefineTagCorners(hidden, t.corners).ok) << "tag " << t.id;
    ++tested;
  }
  EXPECT_GE(tested, 8);  // 9 in this frame
}

TEST(CornerRefine, PartlyHiddenRenderedTagsAreRefusedOrAccurate) {
  // Tags the body hides in part (visibility 0.3-0.9) in the rendered frames: each refinement is
  // refused or within 0.5 px. Measured: all 8 refused.
  int refused = 0, tested = 0;
  double worst = 0;
  for (bool near : {false, true}) {
    for (const tag_test::RenderedFrame& f : Frames(near, kWebcam)) {
      for (const tag_test::TrueTag& t : f.truth) {
        if (t.visibility < 0.3 || t.visibility >= 0.9 || t.shortest_side < 16) continue;
        ++tested;
        const CornerRefinement r = RefineTagCorners(f.gray, t.corners);
        if (!r.ok) {
          ++refused;
          continue;
        }
        for (int k = 0; k < 4; ++k) worst = std::max(worst, (r.corners[k] - t.corners[k]).norm());
      }
    }
  }
  std::printf("partly hidden: %d tags, %d refused, worst accepted corner %.3f px\n", tested, refused, worst);
  EXPECT_GE(tested, 8);
  EXPECT_LE(worst, 0.5);
}

TEST(CornerRefine, LowContrastIsRefused) {
  // The frame's contrast scaled to 1/20 about mid-gray: the tags' edges step by ~6-8 DN, below
  // min_contrast (20 DN); at full contrast the same tags refine.
  const tag_test::RenderedFrame& f = Frames(true, kClean)[0];
  cv::Mat flat;
  f.gray.convertTo(flat, CV_8U, 0.05, 0.95 * 128);
  int tested = 0;
  for (const tag_test::TrueTag& t : f.truth) {
    if (!WellVisible(t)) continue;
    EXPECT_TRUE(RefineTagCorners(f.gray, t.corners).ok) << "tag " << t.id;
    EXPECT_FALSE(RefineTagCorners(flat, t.corners).ok) << "tag " << t.id;
    ++tested;
  }
  EXPECT_GE(tested, 8);  // 9 in this frame
  // No tag at all: a blank image.
  const cv::Mat blank(f.gray.size(), CV_8UC1, cv::Scalar(128));
  for (const tag_test::TrueTag& t : f.truth) {
    if (WellVisible(t)) {
      EXPECT_FALSE(RefineTagCorners(blank, t.corners).ok);
    }
  }
}

TEST(CornerRefine, CornerMovingTooFarIsRefused) {
  // Start 2.5 px off with search_px 1 and no slack: the edges are still found (the coarse search
  // reaches search_px + 1) but the corners move further than allowed.
  const tag_test::RenderedFrame& f = Frames(true, kClean)[0];
  CornerRefineOptions options;
  options.search_px = 1;
  options.max_move_slack_px = 0;
  int tested = 0;
  for (const tag_test::TrueTag& t : f.truth) {
    if (!WellVisible(t) || t.shortest_side < 30) continue;
    Corners start = t.corners;
    const Eigen::Vector2d centre = 0.25 * (start[0] + start[1] + start[2] + start[3]);
    for (Eigen::Vector2d& c : start) c += 1.5 * (c - centre).normalized();
    EXPECT_FALSE(RefineTagCorners(f.gray, start, options).ok) << "tag " << t.id;
    options.max_move_slack_px = 2;
    EXPECT_TRUE(RefineTagCorners(f.gray, start, options).ok) << "tag " << t.id;
    options.max_move_slack_px = 0;
    ++tested;
  }
  EXPECT_GE(tested, 5);
}

TEST(CornerRefine, BadOptionsThrowNamingTheField) {
  const cv::Mat gray(100, 100, CV_8UC1, cv::Scalar(128));
  const Corners square = {Eigen::Vector2d(30, 70), Eigen::Vector2d(70, 70), Eigen::Vector2d(70, 30),
                          Eigen::Vector2d(30, 30)};
  CornerRefineOptions options;
  options.cells_across = 0;
  EXPECT_THROW(RefineTagCorners(gray, square, options), std::invalid_argument);
  options = {};
  options.end_margin = 0.5;
  EXPECT_THROW(RefineTagCorners(gray, square, options), std::invalid_argument);
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] { RefineTagCorners(gray, square, options); }),
            "CornerRefineOptions::end_margin = 0.5: must be at least 0 and below 0.5");
}

TEST(CornerRefineOptionsCheck, RefusesEachBadValueByName) {
  using test_util::CheckMessage;
  EXPECT_EQ(CheckMessage(CornerRefineOptions{}), "");
  CornerRefineOptions options;
  options.cells_across = 0;
  EXPECT_EQ(CheckMessage(options), "CornerRefineOptions::cells_across = 0: must be at least 1");
  options = {};
  options.search_px = -1;
  EXPECT_EQ(CheckMessage(options),
            "CornerRefineOptions::search_px = -1: must be a finite number of pixels, at least 0");
  options.search_px = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckMessage(options),
            "CornerRefineOptions::search_px = inf: must be a finite number of pixels, at least 0");
  options = {};
  options.end_margin = 0.5;
  EXPECT_EQ(CheckMessage(options), "CornerRefineOptions::end_margin = 0.5: must be at least 0 and below 0.5");
  options.end_margin = -0.1;
  EXPECT_EQ(CheckMessage(options), "CornerRefineOptions::end_margin = -0.1: must be at least 0 and below 0.5");
  options = {};
  options.search_px = 0;
  options.end_margin = 0;
  EXPECT_EQ(CheckMessage(options), "");
}

TEST(CornerRefine, CostPerTag) {
  // Timing, reported not asserted (sanitizer builds are 5-10x slower). Measured in Release:
  // 22 us per tag of 30-45 px from corners 0.9 px off (one core of the 2-core build machine).
  const tag_test::RenderedFrame& f = Frames(false, kWebcam)[0];
  std::vector<std::pair<const tag_test::TrueTag*, Corners>> tags;
  for (const tag_test::TrueTag& t : f.truth) {
    if (!WellVisible(t) || t.shortest_side < 30 || t.shortest_side > 45) continue;
    Corners start = t.corners;
    for (Eigen::Vector2d& c : start) c += Eigen::Vector2d(0.6, -0.7);
    tags.emplace_back(&t, start);
  }
  ASSERT_GE(tags.size(), 3u);
  const int repeats = 200;
  int ok = 0;
  const auto begin = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) {
    for (const auto& [t, start] : tags) ok += RefineTagCorners(f.gray, start).ok;
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - begin).count();
  std::printf("RefineTagCorners: %.1f us per tag (%zu tags of 30-45 px)\n", us / (repeats * tags.size()), tags.size());
  EXPECT_EQ(ok, repeats * static_cast<int>(tags.size()));
}

}  // namespace
}  // namespace hanimcap
