// EvaluateMotion's figures on motions whose errors are known exactly.
#include "solve/metrics.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

#include "hanim/builtin_motions.h"
#include "tests/option_check_util.h"

namespace hanimcap {
namespace {

const hanim::Body kBody1{hanim::Skeleton::Build(1)};

hanim::Motion Wave() { return hanim::WaveMotion(kBody1.skeleton(), 1.0, 10); }

double Rad(double deg) { return deg * std::numbers::pi / 180; }

TEST(EvaluateMotion, TheTruthItselfHasNoError) {
  const hanim::Motion m = Wave();
  const solve::MotionError e = solve::EvaluateMotion(kBody1, m, kBody1, m);
  EXPECT_EQ(e.frames, m.num_frames());
  EXPECT_EQ(e.unmatched_frames, 0);
  EXPECT_EQ(e.mpjpe_mm, 0.0);
  EXPECT_EQ(e.joint_angle_rmse_deg, 0.0);
  ASSERT_EQ(e.per_joint.size(), static_cast<size_t>(kBody1.num_joints()));
  EXPECT_EQ(e.per_joint[0].joint, "HumanoidRoot");
}

TEST(EvaluateMotion, AShiftedRootGivesTheShiftAtEveryJoint) {
  const hanim::Motion truth = Wave();
  hanim::Motion est = truth;
  for (hanim::Pose& p : est.frames) p.root_translation += Eigen::Vector3d(0.003, 0, -0.004);
  const solve::MotionError e = solve::EvaluateMotion(kBody1, truth, kBody1, est);
  EXPECT_NEAR(e.mpjpe_mm, 5.0, 1e-9);
  EXPECT_EQ(e.joint_angle_rmse_deg, 0.0);
  for (const solve::JointError& j : e.per_joint) EXPECT_NEAR(j.mpjpe_mm, 5.0, 1e-9) << j.joint;
}

TEST(EvaluateMotion, TenDegreesAtOneElbow) {
  const hanim::Motion truth = Wave();
  hanim::Motion est = truth;
  const int elbow = kBody1.skeleton().JointIndex("l_elbow");
  const int wrist = kBody1.skeleton().JointIndex("l_wrist");
  for (hanim::Pose& p : est.frames)
    p.rotations[elbow] = p.rotations[elbow] * Eigen::Quaterniond(Eigen::AngleAxisd(Rad(10), Eigen::Vector3d::UnitX()));
  const solve::MotionError e = solve::EvaluateMotion(kBody1, truth, kBody1, est);
  const double n = kBody1.num_joints();
  // Only the elbow's local rotation differs (the wrist's is relative to the forearm); the wrist
  // swings about the elbow by 10 degrees: chord 2 r sin(5 deg), r its distance from the x axis
  // through the elbow at rest.
  const Eigen::Vector3d forearm = kBody1.center(wrist) - kBody1.center(elbow);
  const double chord_mm = 2e3 * forearm.tail<2>().norm() * std::sin(Rad(5));
  EXPECT_NEAR(e.joint_angle_rmse_deg, std::sqrt(100 / n), 1e-9);
  EXPECT_NEAR(e.mpjpe_mm, chord_mm / n, 1e-9);
  for (int j = 0; j < kBody1.num_joints(); ++j) {
    EXPECT_NEAR(e.per_joint[j].angle_rmse_deg, j == elbow ? 10.0 : 0.0, 1e-9) << e.per_joint[j].joint;
    EXPECT_NEAR(e.per_joint[j].mpjpe_mm, j == wrist ? chord_mm : 0.0, 1e-9) << e.per_joint[j].joint;
  }
}

TEST(EvaluateMotion, EachMotionThroughItsOwnBody) {
  // The same (rest) pose on a body with a longer left forearm: only the wrist is elsewhere, by
  // where that body puts it. The two bodies' own vertical shifts are part of the answer.
  std::vector<double> scales(kBody1.num_joints(), 1.0);
  scales[kBody1.skeleton().JointIndex("l_elbow")] = 1.1;
  const hanim::Body longer(hanim::Skeleton::Build(1), scales);
  hanim::Motion m = hanim::HoldMotion(kBody1.skeleton(), 0.5, 10);
  const solve::MotionError e = solve::EvaluateMotion(kBody1, m, longer, m);
  double sum = 0;
  for (int j = 0; j < kBody1.num_joints(); ++j) {
    const double d = 1e3 * (longer.center(j) - kBody1.center(j)).norm();
    EXPECT_NEAR(e.per_joint[j].mpjpe_mm, d, 1e-9) << e.per_joint[j].joint;
    sum += d;
  }
  EXPECT_GT(e.per_joint[kBody1.skeleton().JointIndex("l_wrist")].mpjpe_mm, 10.0);
  EXPECT_NEAR(e.mpjpe_mm, sum / kBody1.num_joints(), 1e-9);
  EXPECT_EQ(e.joint_angle_rmse_deg, 0.0);
}

TEST(EvaluateMotion, MatchesFramesByTime) {
  const hanim::Motion truth = Wave();  // 10 frames at 10 fps
  hanim::Motion est;
  est.fps = truth.fps;
  // Truth frame 3 at 10 ms late (within half a period), frame 6 shifted by 100 ms
  // onto frame 7's time: scored against frame 7 and so shows frame 6's difference from it.
  for (int f : {3, 6}) {
    est.t_ns.push_back(truth.t_ns[f] + (f == 3 ? 10'000'000 : 100'000'000));
    est.frames.push_back(truth.frames[f]);
  }
  est.t_ns.push_back(truth.t_ns.back() + 60'000'000);  // after the truth's end: not scored
  est.frames.push_back(truth.frames.back());
  const solve::MotionError e = solve::EvaluateMotion(kBody1, truth, kBody1, est);
  EXPECT_EQ(e.frames, 2);
  EXPECT_EQ(e.unmatched_frames, 1);
  const solve::MotionError frame_6_vs_7 =
      solve::EvaluateMotion(kBody1, hanim::Motion{1, hanim::Table::kCorrected, 10, {0}, {truth.frames[7]}}, kBody1,
                            hanim::Motion{1, hanim::Table::kCorrected, 10, {0}, {truth.frames[6]}});
  EXPECT_GT(frame_6_vs_7.mpjpe_mm, 0.1);
  EXPECT_NEAR(e.mpjpe_mm, frame_6_vs_7.mpjpe_mm / 2, 1e-12);

  est.t_ns = {truth.t_ns.back() + 60'000'000, truth.t_ns.back() + 160'000'000, truth.t_ns.back() + 260'000'000};
  EXPECT_THROW(solve::EvaluateMotion(kBody1, truth, kBody1, est), std::invalid_argument);
}

TEST(EvaluateMotion, AnLoa2EstimateIsScoredOnTheLoa1Joints) {
  const hanim::Motion truth = Wave();
  const hanim::Body body2{hanim::Skeleton::Build(2)};
  hanim::Motion est = truth;
  est.loa = 2;
  for (hanim::Pose& p : est.frames) {
    hanim::Pose p2 = hanim::Pose::Identity(body2.num_joints());
    p2.root_translation = p.root_translation;
    for (int j = 0; j < kBody1.num_joints(); ++j)
      p2.rotations[body2.skeleton().JointIndex(kBody1.skeleton().joints()[j].name)] = p.rotations[j];
    p = p2;
  }
  const solve::MotionError e = solve::EvaluateMotion(kBody1, truth, body2, est);
  ASSERT_EQ(e.per_joint.size(), static_cast<size_t>(kBody1.num_joints()));
  EXPECT_NEAR(e.mpjpe_mm, 0.0, 1e-9);
  EXPECT_NEAR(e.joint_angle_rmse_deg, 0.0, 1e-6);
}

TEST(EvaluateMotion, RejectsABodyThatDoesNotFitItsMotion) {
  const hanim::Motion m = Wave();
  const hanim::Body body2{hanim::Skeleton::Build(2)};
  try {
    solve::EvaluateMotion(kBody1, m, body2, m);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("estimate: motion is for LOA 1, skeleton is LOA 2"), std::string::npos)
        << e.what();
  }
  const hanim::Body body0{hanim::Skeleton::Build(0)};
  EXPECT_THROW(solve::EvaluateMotion(body0, hanim::HoldMotion(body0.skeleton(), 0.2, 10), kBody1, m),
               std::invalid_argument);
}

TEST(EvaluationOptions, CheckNamesTheFieldOfABadValue) {
  EXPECT_EQ(test_util::CheckMessage(solve::EvaluationOptions{}), "");
  EXPECT_EQ(test_util::CheckMessageWith<solve::EvaluationOptions>([](auto& o) { o.time_tolerance_ns = -1; }),
            "EvaluationOptions::time_tolerance_ns = -1: must not be negative (0: half the truth's frame period)");
}

TEST(EvaluateMotion, RefusesOptionsThatFailTheirCheck) {
  const hanim::Motion m = Wave();
  solve::EvaluationOptions options;
  options.time_tolerance_ns = -1;
  EXPECT_THROW(solve::EvaluateMotion(kBody1, m, kBody1, m, options), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
