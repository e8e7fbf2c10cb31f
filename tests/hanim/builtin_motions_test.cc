#include <cmath>

#include <gtest/gtest.h>

#include "hanim/body.h"
#include "hanim/builtin_motions.h"
#include "hanim/rotation.h"

namespace hanim {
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
}  // namespace hanim
