#include "solve/pose_init.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <gtest/gtest.h>

#include "hanim/rotation.h"
#include "tests/option_check_util.h"
#include "tests/solve/projected_frame.h"

namespace hanimcap {
namespace {

using solve_test::Scene;

struct Errors {
  double mean_center_m = 0;  // joint centres, truth vs estimate
  double max_center_m = 0;
  double max_seen_angle_deg = 0;  // global segment orientation, over segments with a tag seen
};

Errors Compare(const Scene& scene, const hanim::Pose& truth, const solve::InitialPose& init,
               const solve::InstantObservations& frame) {
  std::vector<hanim::Rigid> wt, we;
  hanim::SegmentTransforms(scene.body, truth, &wt);
  hanim::SegmentTransforms(scene.body, init.pose, &we);
  const auto pt = hanim::JointPositions(scene.body, wt);
  const auto pe = hanim::JointPositions(scene.body, we);
  std::vector<bool> seen(scene.body.num_joints(), false);
  for (const auto& s : frame.sightings) seen[scene.tags[s.tag].joint] = true;
  Errors e;
  const int n = scene.body.num_joints();
  for (int j = 0; j < n; ++j) {
    const double d = (pt[j] - pe[j]).norm();
    e.mean_center_m += d / n;
    e.max_center_m = std::max(e.max_center_m, d);
    if (seen[j])
      e.max_seen_angle_deg =
          std::max(e.max_seen_angle_deg, hanim::AngleBetween(wt[j].rotation, we[j].rotation) * 180 / M_PI);
  }
  std::printf(
      "joint centres: mean %.1f mm, max %.1f mm; seen segments' orientation: max %.2f deg; tags used %d, rejected %d; "
      "segments seen %d\n",
      e.mean_center_m * 1e3, e.max_center_m * 1e3, e.max_seen_angle_deg, init.tags_used, init.tags_rejected,
      init.segments_seen);
  return e;
}

// Corner noise of a good detection: 0.3 px.
constexpr double kSigmaPx = 0.3;

TEST(EstimateInitialPose, RecoversPosesFromFourCameras) {
  const Scene scene;
  for (const auto& [motion, index] : {std::pair{"walk", 10}, {"squat", 40}, {"wave", 40}}) {
    const hanim::Pose truth = solve_test::MotionPose(scene.body, motion, index);
    const solve::InstantObservations frame = solve_test::Project(scene, truth, kSigmaPx, 7);
    const solve::InitialPose init = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame);
    ASSERT_TRUE(init.ok) << motion;
    EXPECT_GE(init.segments_seen, 15) << motion;
    EXPECT_EQ(init.tags_used + init.tags_rejected, static_cast<int>(frame.sightings.size()));
    const Errors e = Compare(scene, truth, init, frame);
    // Coarse by design: one 4-6 cm tag 2-3 m away fixes its distance to ~1-2 cm, and the chain
    // adds each segment's error to its children. Measured on these three frames: mean 11.3 mm, max
    // 21.8 mm, orientation 6.1 deg at worst; the bounds hold on other frames and seeds of these
    // motions where every limb has a tag of 8 px or more.
    EXPECT_LT(e.mean_center_m, 0.020) << motion;
    EXPECT_LT(e.max_center_m, 0.060) << motion;
    EXPECT_LT(e.max_seen_angle_deg, 10) << motion;
  }
}

TEST(EstimateInitialPose, AWrongTagIsRejected) {
  const Scene scene;
  const hanim::Pose truth = solve_test::MotionPose(scene.body, "squat", 40);
  const solve::InstantObservations clean = solve_test::Project(scene, truth, kSigmaPx, 7);
  const solve::InitialPose reference = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, clean);
  const Errors clean_errors = Compare(scene, truth, reference, clean);
  // A left-forearm tag decoded as a pelvis tag, and a right-forearm tag as a left-hand tag: the
  // corners are real, the id wrong, so each puts its segment far from where the others do.
  auto on = [&](int joint) {
    for (int t = 0; t < static_cast<int>(scene.tags.size()); ++t)
      if (scene.tags[t].joint == joint) return t;
    return -1;
  };
  const auto& sk = scene.body.skeleton();
  for (const auto& [from, to] : {std::pair{"l_elbow", "sacroiliac"}, {"r_elbow", "l_wrist"}}) {
    solve::InstantObservations frame = clean;
    auto it = std::find_if(frame.sightings.begin(), frame.sightings.end(),
                           [&](const solve::TagSighting& s) { return scene.tags[s.tag].joint == sk.JointIndex(from); });
    ASSERT_NE(it, frame.sightings.end());
    it->tag = on(sk.JointIndex(to));
    const solve::InitialPose init = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame);
    ASSERT_TRUE(init.ok);
    EXPECT_EQ(init.tags_rejected, reference.tags_rejected + 1) << from << " as " << to;
    const Errors e = Compare(scene, truth, init, frame);
    // One sighting less on the forearm it came from; everything else as without it (measured:
    // the same errors to 0.1 mm).
    EXPECT_LT(e.max_center_m, clean_errors.max_center_m + 0.005) << from << " as " << to;
    EXPECT_LT(e.mean_center_m, clean_errors.mean_center_m + 0.002) << from << " as " << to;
  }
}

TEST(EstimateInitialPose, AnUnseenSegmentFollowsItsParent) {
  const Scene scene;
  const hanim::Pose truth = solve_test::MotionPose(scene.body, "wave", 40);
  solve::InstantObservations frame = solve_test::Project(scene, truth, kSigmaPx, 7);
  const int wrist = scene.body.skeleton().JointIndex("r_wrist");
  std::erase_if(frame.sightings, [&](const solve::TagSighting& s) { return scene.tags[s.tag].joint == wrist; });
  const solve::InitialPose init = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame);
  ASSERT_TRUE(init.ok);
  EXPECT_LT(hanim::AngleBetween(init.pose.rotations[wrist], Eigen::Quaterniond::Identity()), 1e-12);
  Compare(scene, truth, init, frame);
}

// One camera sees one side of the body: the segments it sees come out as well oriented as with
// four; the rest keep the default pose (in a squat the calves: the joint centres below are off).
TEST(EstimateInitialPose, OneCameraSeesOneSide) {
  const Scene scene;
  const hanim::Pose truth = solve_test::MotionPose(scene.body, "squat", 40);
  solve::InstantObservations frame = solve_test::Project(scene, truth, kSigmaPx, 7);
  std::erase_if(frame.sightings, [](const solve::TagSighting& s) { return s.rig_camera != 0; });
  const solve::InitialPose init = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame);
  ASSERT_TRUE(init.ok);
  const Errors e = Compare(scene, truth, init, frame);
  EXPECT_GE(init.segments_seen, 10);
  EXPECT_LT(e.max_seen_angle_deg, 10);  // measured 3.3 deg
}

TEST(EstimateInitialPose, NothingSeenIsNotOkAndBadIndicesThrow) {
  const Scene scene;
  solve::InstantObservations frame;
  const solve::InitialPose init = solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame);
  EXPECT_FALSE(init.ok);
  EXPECT_EQ(init.segments_seen, 0);
  EXPECT_EQ(init.pose.rotations.size(), static_cast<size_t>(scene.body.num_joints()));
  frame = solve_test::Project(scene, solve_test::MotionPose(scene.body, "walk", 10), kSigmaPx, 7);
  frame.sightings[0].rig_camera = 9;
  EXPECT_THROW(solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame), std::invalid_argument);
  frame.sightings[0].rig_camera = 0;
  frame.sightings[0].tag = -1;
  EXPECT_THROW(solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, frame), std::invalid_argument);
}

TEST(InitOptions, CheckNamesTheFieldOfABadValue) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(solve::InitOptions{}), "");
  EXPECT_EQ(CheckMessageWith<solve::InitOptions>([](auto& o) { o.max_rotation_deg = 0; }),
            "InitOptions::max_rotation_deg = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::InitOptions>([](auto& o) { o.max_center_m = -0.1; }),
            "InitOptions::max_center_m = -0.1: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::InitOptions>([](auto& o) { o.max_joint_gap_m = 0; }),
            "InitOptions::max_joint_gap_m = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::InitOptions>([](auto& o) { o.max_reprojection_px = 0; }),
            "InitOptions::max_reprojection_px = 0: must be positive");
}

TEST(EstimateInitialPose, RefusesOptionsThatFailTheirCheck) {
  const Scene scene;
  solve::InitOptions options;
  options.max_center_m = 0;
  EXPECT_THROW(solve::EstimateInitialPose(scene.body, scene.tags, scene.rig, {}, options), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
