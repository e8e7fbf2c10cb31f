#include "solve/triangulate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <gtest/gtest.h>

#include "hanim/rotation.h"
#include "solve/pose_init.h"
#include "tests/option_check_util.h"
#include "tests/solve/projected_frame.h"

namespace hanimcap {
namespace {

using solve_test::Scene;

std::vector<Eigen::Vector3d> TrueTagCenters(const Scene& scene, const hanim::Pose& pose) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(scene.body, pose, &world);
  std::vector<Eigen::Vector3d> out;
  for (const hanim::PlacedTag& t : scene.tags) out.push_back(world[t.joint] * t.T_rest_tag.translation);
  return out;
}

struct JointErrors {
  double mean_m = 0;
  double max_m = 0;
};

JointErrors JointError(const Scene& scene, const hanim::Pose& a, const hanim::Pose& b) {
  std::vector<hanim::Rigid> wa, wb;
  hanim::SegmentTransforms(scene.body, a, &wa);
  hanim::SegmentTransforms(scene.body, b, &wb);
  const auto pa = hanim::JointPositions(scene.body, wa);
  const auto pb = hanim::JointPositions(scene.body, wb);
  JointErrors e;
  for (size_t j = 0; j < pa.size(); ++j) {
    e.mean_m += (pa[j] - pb[j]).norm() / pa.size();
    e.max_m = std::max(e.max_m, (pa[j] - pb[j]).norm());
  }
  return e;
}

TEST(TagCenterPixel, IsTheProjectedCentreNotTheCornerMean) {
  // A 6-cm tag 0.5 m from a distorting camera, turned 60 degrees away: perspective shifts its
  // centre's image off the corners' mean by about a pixel.
  const Scene scene;
  const calib::RigCamera& cam = scene.rig.cameras[0];
  const Eigen::Vector3d center_cam(0.15, -0.1, 0.5);
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(60 * M_PI / 180, Eigen::Vector3d::UnitY()));
  std::array<Eigen::Vector2d, 4> corners;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  const auto local = hanim::TagCornersInTagFrame(0.06);
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(calib::ProjectPoint(cam.camera, center_cam + tilt * local[k], &corners[k]));
    mean += corners[k] / 4;
  }
  Eigen::Vector2d expected, got;
  ASSERT_TRUE(calib::ProjectPoint(cam.camera, center_cam, &expected));
  ASSERT_TRUE(solve::TagCenterPixel(cam.camera, corners, &got));
  EXPECT_LT((got - expected).norm(), 1e-6);  // exact up to the undistortion's 1e-12 residual
  EXPECT_GT((mean - expected).norm(), 0.5);
}

TEST(TriangulatePoint, ExactWithoutNoiseAndRejectsTooFewCameras) {
  const Scene scene;
  const Eigen::Vector3d X(0.2, 1.3, -0.1);
  std::vector<solve::PointObservation> obs;
  for (int c = 0; c < 4; ++c) {
    solve::PointObservation o{c, {}};
    ASSERT_TRUE(calib::ProjectWorldPoint(scene.rig.cameras[c], X, &o.uv));
    obs.push_back(o);
  }
  const solve::TriangulatedPoint p = solve::TriangulatePoint(scene.rig, obs);
  ASSERT_TRUE(p.ok);
  EXPECT_EQ(p.cameras, 4);
  EXPECT_LT((p.point - X).norm(), 1e-9);
  EXPECT_LT(p.rms_px, 1e-6);
  EXPECT_FALSE(solve::TriangulatePoint(scene.rig, {obs[0]}).ok);
  EXPECT_THROW(solve::TriangulatePoint(scene.rig, {obs[0], {7, obs[1].uv}}), std::invalid_argument);
}

TEST(TriangulateTagCenters, WithinTheNoiseOfTheCorners) {
  const Scene scene;
  const hanim::Pose truth = solve_test::MotionPose(scene.body, "walk", 40);
  const std::vector<Eigen::Vector3d> centers = TrueTagCenters(scene, truth);
  const double sigma_px = 0.3;
  const solve::InstantObservations frame = solve_test::Project(scene, truth, sigma_px, 11);
  const std::vector<solve::TagPoint> points = solve::TriangulateTagCenters(scene.rig, frame);
  double sum2 = 0, worst = 0, rms_px = 0;
  for (const solve::TagPoint& p : points) {
    const double e = (p.triangulated.point - centers[p.tag]).norm();
    sum2 += e * e;
    worst = std::max(worst, e);
    rms_px += p.triangulated.rms_px / points.size();
  }
  const double rms = std::sqrt(sum2 / points.size());
  std::printf("%zu points: error RMS %.2f mm, max %.2f mm, mean reprojection RMS %.3f px\n", points.size(), rms * 1e3,
              worst * 1e3, rms_px);
  // The default set's tags seen from two cameras or more (measured: 22 of 57).
  EXPECT_GE(points.size(), 15u);
  // A centre from four corners at sigma_px each is good to about sigma_px / 2 per image; one pixel
  // is ~3 mm at 2.5 m for f = 800 px, so ~0.5 mm per ray, worse along the rays' bisector when
  // only two cameras meet at a narrow angle. Measured: RMS 1.05 mm, max 1.86 mm.
  EXPECT_LT(rms, 1.5e-3);
  EXPECT_LT(worst, 5e-3);
  // Two cameras leave one degree of freedom in the residual, four leave five out of eight: the
  // reprojection RMS stays below the centre's noise. Measured: 0.13 px.
  EXPECT_LT(rms_px, sigma_px);
}

TEST(FitSkeletonToPoints, RecoversThePoseFromTheInitialisation) {
  const Scene scene;
  for (const auto& [motion, index] : {std::pair{"walk", 10}, {"squat", 40}, {"wave", 40}}) {
    const hanim::Pose truth = solve_test::MotionPose(scene.body, motion, index);
    const solve::InstantObservations frame = solve_test::Project(scene, truth, 0.3, 12);
    const solve::InitialPose init = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame);
    ASSERT_TRUE(init.ok);
    const std::vector<solve::TagPoint> points = solve::TriangulateTagCenters(scene.rig, frame);
    hanim::Pose fitted;
    const solve::FitStats stats = solve::FitSkeletonToPoints(scene.body, scene.tags, points, init.pose, &fitted);
    const JointErrors before = JointError(scene, truth, init.pose), after = JointError(scene, truth, fitted);
    std::printf(
        "%s: joint centres mean %.1f / max %.1f mm at the start, %.1f / %.1f mm fitted; %d points, residual %.2f mm, "
        "%d iterations\n",
        motion, before.mean_m * 1e3, before.max_m * 1e3, after.mean_m * 1e3, after.max_m * 1e3, stats.points,
        stats.rms_mm, stats.iterations);
    EXPECT_TRUE(stats.converged);
    EXPECT_EQ(stats.points, static_cast<int>(points.size()));
    // The residual is the triangulation's error (~1 mm RMS, above) less what the fit absorbs.
    EXPECT_LT(stats.rms_mm, 1.5);
    // Where the segments carry triangulated tags the fit is as good as the points (measured: wave
    // mean 0.6 / max 1.2 mm, squat 0.8 / 2.4 mm); a segment with one point or none keeps a free
    // twist or its start (walk frame 10, 19 points: 2.1 / 14.3 mm). The baseline's weakness, which
    // the comparison with the direct solver is about.
    EXPECT_LT(after.mean_m, 0.005) << motion;
    EXPECT_LT(after.mean_m, before.mean_m) << motion;
  }
}

TEST(FitSkeletonToPoints, OneWrongPointDoesNotPullTheSkeleton) {
  const Scene scene;
  const hanim::Pose truth = solve_test::MotionPose(scene.body, "squat", 40);
  const solve::InstantObservations frame = solve_test::Project(scene, truth, 0.3, 13);
  std::vector<solve::TagPoint> points = solve::TriangulateTagCenters(scene.rig, frame);
  ASSERT_FALSE(points.empty());
  const solve::InitialPose init = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame);
  hanim::Pose clean, dirty;
  solve::FitSkeletonToPoints(scene.body, scene.tags, points, init.pose, &clean);
  points.front().triangulated.point += Eigen::Vector3d(0.15, 0, 0);
  solve::FitSkeletonToPoints(scene.body, scene.tags, points, init.pose, &dirty);
  const JointErrors shift = JointError(scene, clean, dirty);
  std::printf("clean fit mean %.1f mm from the truth; a point 15 cm off moves the joints by mean %.2f / max %.2f mm\n",
              JointError(scene, truth, clean).mean_m * 1e3, shift.mean_m * 1e3, shift.max_m * 1e3);
  // Under the Huber loss the wrong point pulls with a constant force of 3 sigmas (6 mm) instead of
  // 75 sigmas.
  EXPECT_LT(shift.max_m, 0.005);
}

TEST(TriangulationOptions, CheckNamesTheFieldOfABadValue) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(solve::TriangulationOptions{}), "");
  EXPECT_EQ(CheckMessageWith<solve::TriangulationOptions>([](auto& o) { o.gauss_newton_steps = -1; }),
            "TriangulationOptions::gauss_newton_steps = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<solve::TriangulationOptions>([](auto& o) { o.max_rms_px = 0; }),
            "TriangulationOptions::max_rms_px = 0: must be positive");
}

TEST(FitOptions, CheckNamesTheFieldOfABadValue) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(solve::FitOptions{}), "");
  EXPECT_EQ(CheckMessageWith<solve::FitOptions>([](auto& o) { o.point_sigma_m = 0; }),
            "FitOptions::point_sigma_m = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::FitOptions>([](auto& o) { o.huber_sigmas = 0; }),
            "FitOptions::huber_sigmas = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::FitOptions>([](auto& o) { o.prior_rotation_sigma_rad = -1; }),
            "FitOptions::prior_rotation_sigma_rad = -1: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::FitOptions>([](auto& o) { o.joint_limit_sigma_rad = 0; }),
            "FitOptions::joint_limit_sigma_rad = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::FitOptions>([](auto& o) { o.max_iterations = -1; }),
            "FitOptions::max_iterations = -1: must not be negative");
}

TEST(TriangulateThenFit, RefuseOptionsThatFailTheirCheck) {
  const Scene scene;
  solve::TriangulationOptions triangulation;
  triangulation.max_rms_px = 0;
  EXPECT_THROW(solve::TriangulatePoint(scene.rig, {}, triangulation), std::invalid_argument);
  EXPECT_THROW(solve::TriangulateTagCenters(scene.rig, {}, triangulation), std::invalid_argument);
  solve::FitOptions fit;
  fit.point_sigma_m = 0;
  hanim::Pose pose;
  EXPECT_THROW(solve::FitSkeletonToPoints(scene.body, scene.tags, {}, hanim::Pose::Identity(scene.body.num_joints()),
                                          &pose, fit),
               std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
