// RefineTagCorners with a lens model (CornerRefineOptions::lens): on an equidistant fisheye the
// tag's edges are bent in the image, and straight lines fitted to them put the corners outward;
// fitted in the lens's undistorted pixels they do not. Without distortion the lens changes nothing.
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "calib/camera_lens.h"
#include "capture/corner_refine.h"
#include "capture/tag_detector.h"
#include "tests/capture/tag_test_util.h"

namespace hanimcap {
namespace {

using capture::CornerRefinement;
using capture::CornerRefineOptions;
using capture::RefineTagCorners;

// A fisheye (f 600 px, 146 degrees across the diagonal) 1 m from the chest, turned 50 degrees away
// from it: the figure's tags lie 30-70 degrees off the axis, 15-60 px.
calib::RigCamera SideFisheye() {
  const Eigen::Vector3d eye(0.25, 1.25, 1.0), chest(0, 1.05, 0);
  const Eigen::Vector3d turned = Eigen::AngleAxisd(50 * M_PI / 180, Eigen::Vector3d::UnitY()) * (chest - eye);
  calib::RigCamera c = tag_test::Camera(1280, 720, 600, eye, eye + turned);
  c.camera.model = calib::CameraModel::kFisheyeEquidistant;
  c.camera.distortion = {0.02, -0.01, 0.004, -0.001, 0};
  return c;
}

struct RadialBias {
  int corners = 0, refused = 0;
  double radial = 0, sum_sq = 0;
  double Mean() const { return radial / corners; }
  double Rms() const { return std::sqrt(sum_sq / corners); }
};

// Every well visible tag with a corner 40-60 degrees off the axis, refined from its true corners
// moved by up to 1 px (four draws); the error of those corners along the direction away from the
// principal point, and the RMS of their 2-D error.
void Refine(const calib::Camera& camera, const tag_test::RenderedFrame& frame, const CornerRefineOptions& options,
            RadialBias* bias) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), unit(0, 1);
  const Eigen::Vector2d centre(camera.cx(), camera.cy());
  for (const tag_test::TrueTag& t : frame.truth) {
    if (t.visibility < 0.9 || t.shortest_side < 16) continue;
    for (int draw = 0; draw < 4; ++draw) {
      std::array<Eigen::Vector2d, 4> start = t.corners;
      for (Eigen::Vector2d& c : start) {
        const double a = angle(rng);
        c += std::sqrt(unit(rng)) * Eigen::Vector2d(std::cos(a), std::sin(a));
      }
      const CornerRefinement r = RefineTagCorners(frame.gray, start, options);
      if (!r.ok) {
        ++bias->refused;
        continue;
      }
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3d ray;
        if (!calib::UnprojectPixel(camera, t.corners[k], &ray))
          throw std::logic_error("a true corner outside the lens");
        const double theta = std::acos(ray.normalized().z()) * 180 / M_PI;
        if (theta < 40 || theta > 60) continue;
        const Eigen::Vector2d e = r.corners[k] - t.corners[k];
        bias->radial += e.dot((t.corners[k] - centre).normalized());
        bias->sum_sq += e.squaredNorm();
        ++bias->corners;
      }
    }
  }
}

TEST(CornerRefineLens, FisheyeCornersAreNotPushedOutward) {
  // Noise-free and uncompressed, so that what is left is the fit's own bias. Measured (two frames,
  // corners 40-60 degrees off the axis): without the lens 112 corners, radial bias +0.124 px, RMS
  // 0.137 px, 12 refinements refused (bent edges scatter about a straight line); with it 128
  // corners, bias +0.00004 px, RMS 0.027 px, 8 refused.
  const calib::RigCamera rc = SideFisheye();
  tag_test::Scene scene(rc, {0, 0, 1});
  CornerRefineOptions straight, bent;
  bent.lens = calib::LensOf(rc.camera);
  RadialBias before, after;
  for (int i : {0, 20}) {
    const tag_test::RenderedFrame frame = scene.Render({tag_test::MotionPose("walk", i)});
    Refine(rc.camera, frame, straight, &before);
    Refine(rc.camera, frame, bent, &after);
  }
  std::printf(
      "40-60 deg: without the lens %d corners (%d refused), radial bias %+.4f px, RMS %.4f px; with it %d (%d), %+.4f "
      "px, %.4f px\n",
      before.corners, before.refused, before.Mean(), before.Rms(), after.corners, after.refused, after.Mean(),
      after.Rms());
  ASSERT_GT(before.corners, 100);
  ASSERT_GE(after.corners, before.corners);
  EXPECT_GT(before.Mean(), 0.05);  // the bias the lens removes is there
  EXPECT_LT(std::abs(after.Mean()), 0.01);
  EXPECT_LT(after.Rms(), 0.5 * before.Rms());
}

TEST(CornerRefineLens, UndistortedLensChangesNothing) {
  // A pinhole without distortion: the undistorted pixels are the image's (to Newton's 1e-12), so the
  // corners agree to rounding. Measured over 9 tags: 1.4e-14 px apart, covariances 5e-13 relative.
  const calib::RigCamera rc = tag_test::Camera(1280, 720, 1000, {0.25, 1.25, 1.0}, {0, 1.05, 0});
  const tag_test::RenderedFrame frame = tag_test::Render(rc, {tag_test::MotionPose("walk", 0)}, {2, 90, 1});
  CornerRefineOptions with_lens;
  with_lens.lens = calib::LensOf(rc.camera);
  int compared = 0;
  double worst = 0, worst_cov = 0;
  for (const tag_test::TrueTag& t : frame.truth) {
    if (t.visibility < 0.9 || t.shortest_side < 16) continue;
    const CornerRefinement a = RefineTagCorners(frame.gray, t.corners, {}),
                           b = RefineTagCorners(frame.gray, t.corners, with_lens);
    ASSERT_EQ(a.ok, b.ok);
    if (!a.ok) continue;
    for (int k = 0; k < 4; ++k) {
      worst = std::max(worst, (a.corners[k] - b.corners[k]).norm());
      worst_cov = std::max(worst_cov, ((a.corner_cov[k] - b.corner_cov[k]).norm() / a.corner_cov[k].norm()));
    }
    EXPECT_NEAR(a.edge_rms, b.edge_rms, 1e-9);
    ++compared;
  }
  std::printf("%d tags: corners at most %.2g px apart, covariances %.2g relative\n", compared, worst, worst_cov);
  ASSERT_GE(compared, 8);
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_cov, 1e-6);
}

TEST(CornerRefineLens, DetectorPassesTheLensOn) {
  // TagDetectorOptions::refine.lens reaches the refinement (the tracker copies the same options).
  // Measured on the frame of the first test: 24 corners 40-60 degrees off the axis, mean radial
  // error +0.107 px without the lens, +0.0003 px with it.
  const calib::RigCamera rc = SideFisheye();
  const tag_test::RenderedFrame frame = tag_test::Render(rc, {tag_test::MotionPose("walk", 0)}, {0, 0, 1});
  const Eigen::Vector2d centre(rc.camera.cx(), rc.camera.cy());
  double mean[2] = {0, 0};
  int corners[2] = {0, 0};
  for (int with_lens = 0; with_lens < 2; ++with_lens) {
    capture::TagDetectorOptions options;
    if (with_lens) options.refine.lens = calib::LensOf(rc.camera);
    capture::TagDetector detector(options);
    capture::FrameDetections detections;
    detector.Detect(frame.gray, &detections);
    for (const capture::TagObservation& o : detections.tags) {
      const tag_test::TrueTag* t = frame.Find(o.id);
      if (!t) continue;
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3d ray;
        if (!calib::UnprojectPixel(rc.camera, t->corners[k], &ray)) continue;
        const double theta = std::acos(ray.normalized().z()) * 180 / M_PI;
        if (theta < 40 || theta > 60) continue;
        mean[with_lens] += (o.corners[k] - t->corners[k]).dot((t->corners[k] - centre).normalized());
        ++corners[with_lens];
      }
    }
    mean[with_lens] /= std::max(1, corners[with_lens]);
  }
  std::printf("detector, 40-60 deg: %d corners, radial bias %+.4f px without the lens; %d, %+.4f px with it\n",
              corners[0], mean[0], corners[1], mean[1]);
  ASSERT_GE(corners[0], 16);
  EXPECT_GT(mean[0], 0.05);
  EXPECT_LT(std::abs(mean[1]), 0.02);
}

}  // namespace
}  // namespace hanimcap
