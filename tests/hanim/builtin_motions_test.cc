#include <cmath>

#include <gtest/gtest.h>

#include "hanim/body.h"
#include "hanim/builtin_motions.h"
#include "hanim/rotation.h"

namespace hanimcap::hanim {
namespace {

TEST(BuiltinMotions, ValidAtEveryLoa) {
  for (int loa = 0; loa <= 3; ++loa) {
    const Skeleton s = Skeleton::Build(loa);
    for (const std::string& name : BuiltinMotionNames()) {
      const Motion m = BuiltinMotion(name, s, 2.0, 30);
      EXPECT_NO_THROW(CheckMotion(m, s)) << name << " LOA " << loa;
      EXPECT_EQ(m.num_frames(), 60) << name;
      EXPECT_EQ(m.t_ns[1], 33333333);
    }
  }
  EXPECT_THROW(BuiltinMotion("moonwalk", Skeleton::Build(1), 1, 30), std::invalid_argument);
}

TEST(AppendMotion, BlendsFromOneMotionIntoTheNextWithoutAJump) {
  const Skeleton s = Skeleton::Build(1);
  Motion m = BuiltinMotion("squat", s, 1.0, 30);
  const Motion walk = BuiltinMotion("walk", s, 1.0, 30);
  const Pose last = m.frames.back();
  AppendMotion(&m, walk, 0.5);
  EXPECT_NO_THROW(CheckMotion(m, s));
  ASSERT_EQ(m.num_frames(), 30 + 15 + 30);
  for (int f = 1; f < m.num_frames(); ++f) EXPECT_NEAR(m.t_ns[f] - m.t_ns[f - 1], 33333333, 1) << f;
  // The blend's 15 frames run from the squat's last pose to the walk's first along a smoothstep
  // w(u) = 3u^2 - 2u^3, u = k / 16: the root's steps are the differences of w times the distance.
  const auto step = [&](int f) { return (m.frames[f].root_translation - m.frames[f - 1].root_translation).norm(); };
  const auto w = [](double u) { return u * u * (3 - 2 * u); };
  const double distance = (walk.frames[0].root_translation - last.root_translation).norm();
  EXPECT_NEAR(step(30), w(1.0 / 16) * distance, 1e-12);
  EXPECT_NEAR(step(37), (w(8.0 / 16) - w(7.0 / 16)) * distance, 1e-12);
  EXPECT_NEAR(step(45), (1 - w(15.0 / 16)) * distance, 1e-12);
  EXPECT_EQ(m.frames[45].root_translation, walk.frames[0].root_translation);
  EXPECT_LT(AngleBetween(m.frames[30].rotations[3], last.rotations[3]),
            AngleBetween(walk.frames[0].rotations[3], last.rotations[3]));
  Motion other = BuiltinMotion("walk", s, 1.0, 60);
  EXPECT_THROW(AppendMotion(&other, walk, 0.5), std::invalid_argument);
}

TEST(BuiltinMotions, WaveRaisesTheRightHand) {
  const Skeleton s = Skeleton::Build(1);
  const Body body(s);
  const Motion m = WaveMotion(s, 2.0, 30);
  std::vector<Rigid> world;
  SegmentTransforms(body, m.frames.back(), &world);
  const auto joints = JointPositions(body, world);
  const int wrist = s.JointIndex("r_wrist"), shoulder = s.JointIndex("r_shoulder");
  EXPECT_GT(joints[wrist].y(), joints[shoulder].y());
  EXPECT_LT(AngleBetween(m.frames.front().rotations[shoulder], Eigen::Quaterniond::Identity()), 1e-12);
}

TEST(BuiltinMotions, RangeOfMotionMovesOneJointAtATime) {
  const Skeleton s = Skeleton::Build(1);
  const Motion m = RangeOfMotion(s, 1.0, 30);
  for (const Pose& p : m.frames) {
    int moving = 0;
    for (const auto& q : p.rotations) moving += AngleBetween(q, Eigen::Quaterniond::Identity()) > 1e-12;
    EXPECT_LE(moving, 1);
  }
  // The knee only flexes backwards (positive x), as far as 110 degrees: at 30 fps and a third of
  // a second per axis, the sampled peak is 110 * sin(2 pi * 2/10).
  const int knee = s.JointIndex("l_knee");
  double most = 0;
  for (const Pose& p : m.frames) most = std::max(most, AngleBetween(p.rotations[knee], Eigen::Quaterniond::Identity()));
  EXPECT_NEAR(most * 180 / M_PI, 110 * std::sin(0.4 * M_PI), 1e-6);
}

}  // namespace
}  // namespace hanimcap::hanim
