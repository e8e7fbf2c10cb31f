// The soft joint limits: their Euler angles against hanim's conversion, the built-in motions inside
// them, and the residual outside.
#include <numbers>

#include <gtest/gtest.h>

#include "hanim/builtin_motions.h"
#include "hanim/rotation.h"
#include "solve/joint_limits.h"

namespace hanimcap::solve {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(JointLimits, EulerAnglesAreHanimsXZY) {
  const hanim::EulerOrder xzy = *hanim::ParseEulerOrder("XZY");
  for (const Eigen::Vector3d& xzy_angles :
       {Eigen::Vector3d(0.3, -0.2, 1.1), Eigen::Vector3d(-2.5, 1.2, -0.4), Eigen::Vector3d(1.9, 0.01, 3.0)}) {
    const Eigen::Quaterniond q = hanim::FromEuler(xzy_angles, xzy);
    const Eigen::Vector3d a = EulerXZY(q);  // per axis x, y, z
    EXPECT_NEAR(a.x(), xzy_angles[0], 1e-12);
    EXPECT_NEAR(a.z(), xzy_angles[1], 1e-12);
    EXPECT_NEAR(a.y(), xzy_angles[2], 1e-12);
  }
}

TEST(JointLimits, BuiltinMotionsStayInside) {
  const hanim::Skeleton skeleton = hanim::Skeleton::Build(1);
  const std::vector<JointLimit> limits = DefaultJointLimits(skeleton);
  EXPECT_EQ(limits.size(), 15u);  // all 18 LOA 1 joints but the root and the shoulders
  for (const std::string name : {"rom", "walk", "squat", "arms", "hold"}) {
    const hanim::Motion m = hanim::BuiltinMotion(name, skeleton, 20, 10);
    for (int f = 0; f < m.num_frames(); ++f) {
      for (const JointLimit& l : limits) {
        ASSERT_EQ(LimitExcess(l, m.frames[f].rotations[l.joint]), Eigen::Vector3d::Zero())
            << name << " frame " << f << " " << skeleton.joints()[l.joint].name;
      }
    }
  }
}

TEST(JointLimits, KneesAndElbowsBendOneWayOnBothSides) {
  const hanim::Skeleton skeleton = hanim::Skeleton::Build(1);
  const auto about_x = [](double deg) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitX()));
  };
  for (const JointLimit& l : DefaultJointLimits(skeleton)) {
    const std::string& name = skeleton.joints()[l.joint].name;
    if (name.ends_with("knee")) {
      EXPECT_EQ(LimitExcess(l, about_x(90)), Eigen::Vector3d::Zero()) << name;
      EXPECT_NEAR(LimitExcess(l, about_x(-20)).x(), -15 * kDeg, 1e-12) << name;  // 5 deg of hyperextension allowed
    }
    if (name.ends_with("elbow")) {
      EXPECT_EQ(LimitExcess(l, about_x(-90)), Eigen::Vector3d::Zero()) << name;
      EXPECT_NEAR(LimitExcess(l, about_x(20)).x(), 15 * kDeg, 1e-12) << name;
    }
  }
  // The left hip abducts to +z as far as the right one does to -z.
  const auto limit_of = [&](const char* joint) {
    for (const JointLimit& l : DefaultJointLimits(skeleton)) {
      if (l.joint == skeleton.JointIndex(joint)) return l;
    }
    return JointLimit{};
  };
  EXPECT_EQ(limit_of("l_hip").hi.z(), -limit_of("r_hip").lo.z());
  EXPECT_EQ(limit_of("l_hip").lo.x(), limit_of("r_hip").lo.x());
}

TEST(JointLimits, ResidualGrowsAtSigmaOutside) {
  JointLimitCost cost{{0, Eigen::Vector3d::Constant(-0.5), Eigen::Vector3d::Constant(0.5)}, 0.05};
  const Eigen::Quaterniond inside(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond outside(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()));
  Eigen::Vector3d r;
  cost(inside.coeffs().data(), r.data());
  EXPECT_EQ(r, Eigen::Vector3d::Zero());
  cost(outside.coeffs().data(), r.data());
  EXPECT_NEAR(r.y(), 0.1 / 0.05, 1e-12);
  EXPECT_EQ(r.x(), 0);
  EXPECT_EQ(r.z(), 0);
}

}  // namespace
}  // namespace hanimcap::solve
