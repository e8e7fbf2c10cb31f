// Forward kinematics against hand-computed rotations, scaling, and rotation conversions.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "hanim/body.h"
#include "hanim/rotation.h"

namespace hanimcap::hanim {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Quaterniond RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

// The left arm chain at LOA 1: shoulder 90 deg about +z swings the arm out to the side
// (down -> +x); the elbow then turns 90 deg about +x in the arm's frame.
TEST(Kinematics, LeftArmChainByHand) {
  const Body body(Skeleton::Build(1));
  const Skeleton& s = body.skeleton();
  const int shoulder = s.JointIndex("l_shoulder"), elbow = s.JointIndex("l_elbow"), wrist = s.JointIndex("l_wrist");
  Pose pose = Pose::Identity(s.num_joints());
  pose.rotations[shoulder] = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ());
  pose.rotations[elbow] = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX());
  std::vector<Rigid> world;
  SegmentTransforms(body, pose, &world);
  const auto p = JointPositions(body, world);

  const Eigen::Vector3d cs = body.center(shoulder), ce = body.center(elbow), cw = body.center(wrist);
  // Rz(90): (x, y, z) -> (-y, x, z).
  const Eigen::Vector3d d1 = ce - cs;
  const Eigen::Vector3d elbow_expected = cs + Eigen::Vector3d(-d1.y(), d1.x(), d1.z());
  EXPECT_LT((p[elbow] - elbow_expected).norm(), 1e-12);
  // The forearm offset is first turned by Rx(90): (x, y, z) -> (x, -z, y), then by Rz(90).
  const Eigen::Vector3d d2 = cw - ce;
  const Eigen::Vector3d rx(d2.x(), -d2.z(), d2.y());
  const Eigen::Vector3d wrist_expected = elbow_expected + Eigen::Vector3d(-rx.y(), rx.x(), rx.z());
  EXPECT_LT((p[wrist] - wrist_expected).norm(), 1e-12);
  // Joints above the shoulder did not move.
  EXPECT_LT((p[s.JointIndex("skullbase")] - body.center(s.JointIndex("skullbase"))).norm(), 1e-15);
  // The hand's sites move rigidly with the wrist.
  const auto sites = SitePositions(body, world);
  const int tip = s.SiteIndex("l_hand_tip");
  EXPECT_NEAR((sites[tip] - p[wrist]).norm(), (body.site(tip) - cw).norm(), 1e-12);
}

TEST(Kinematics, RootTranslationAndRotationMoveEverything) {
  const Body body(Skeleton::Build(2));
  Pose pose = Pose::Identity(body.num_joints());
  pose.root_translation = {0.5, -0.1, 2.0};
  pose.rotations[0] = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitY());
  std::vector<Rigid> world;
  SegmentTransforms(body, pose, &world);
  const auto p = JointPositions(body, world);
  const Eigen::Vector3d root = body.center(0);
  for (int j = 0; j < body.num_joints(); ++j) {
    const Eigen::Vector3d d = body.center(j) - root;  // turned half round about +y: (x, y, z) -> (-x, y, -z)
    const Eigen::Vector3d expected = root + Eigen::Vector3d(-d.x(), d.y(), -d.z()) + pose.root_translation;
    EXPECT_LT((p[j] - expected).norm(), 1e-12) << body.skeleton().joints()[j].name;
  }
}

TEST(Kinematics, TemplatedOnTheScalar) {
  // float instantiation must agree with double: the same code runs on ceres::Jet later.
  const Body body(Skeleton::Build(1));
  std::mt19937 rng(7);
  Pose pd = Pose::Identity(body.num_joints());
  PoseT<float> pf = PoseT<float>::Identity(body.num_joints());
  for (int j = 0; j < body.num_joints(); ++j) {
    pd.rotations[j] = RandomRotation(rng);
    pf.rotations[j] = pd.rotations[j].cast<float>();
  }
  std::vector<Rigid> wd;
  std::vector<RigidT<float>> wf;
  SegmentTransforms(body, pd, &wd);
  SegmentTransforms(body, pf, &wf);
  const auto sd = SitePositions(body, wd);
  const auto sf = SitePositions(body, wf);
  for (size_t i = 0; i < sd.size(); ++i) EXPECT_LT((sd[i] - sf[i].cast<double>()).norm(), 1e-5);
}

TEST(Body, ScalingMovesChildrenAndSites) {
  const Skeleton skeleton = Skeleton::Build(1);
  const int knee = skeleton.JointIndex("l_knee"), ankle = skeleton.JointIndex("l_ankle");
  const int hip = skeleton.JointIndex("l_hip");
  std::vector<double> scales(skeleton.num_joints(), 1.0);
  scales[knee] = 1.1;  // the calf
  const Body base(skeleton);
  const Body body(skeleton, scales);
  EXPECT_NEAR(body.SegmentLength(knee), 1.1 * base.SegmentLength(knee), 1e-12);
  EXPECT_NEAR(body.SegmentLength(hip), base.SegmentLength(hip), 1e-12);
  // The calf is 1.1x longer; the body is lifted so the left foot's lowest point stays on the floor...
  const double lift = (body.center(ankle) - body.center(knee)).y() - (base.center(ankle) - base.center(knee)).y();
  EXPECT_LT(lift, 0);
  // ...and the sites of the calf's children moved with the ankle.
  const int heel = skeleton.SiteIndex("l_calcaneous_post");
  EXPECT_LT(((body.site(heel) - body.center(ankle)) - (base.site(heel) - base.center(ankle))).norm(), 1e-12);
  EXPECT_GT(body.Height(), base.Height() - 1e-12);
  EXPECT_THROW(Body(skeleton, std::vector<double>(3, 1.0)), std::invalid_argument);
  scales[knee] = -1;
  EXPECT_THROW(Body(skeleton, scales), std::invalid_argument);
}

TEST(Body, DefaultHeight) {
  // skull_tip (1.7504) above the lowest corrected point (r_midtarsal's centre at 0.0000).
  EXPECT_NEAR(Body(Skeleton::Build(1)).Height(), 1.7504, 1e-12);
  EXPECT_NEAR(Body(Skeleton::Build(3)).Height(), 1.7504, 1e-12);
  std::vector<double> half(Skeleton::Build(1).num_joints(), 0.5);
  EXPECT_NEAR(Body(Skeleton::Build(1), half).Height(), 0.5 * 1.7504, 1e-12);
}

TEST(Rotation, EulerRoundTripEveryOrder) {
  std::mt19937 rng(1);
  for (const EulerOrder& order : AllEulerOrders()) {
    for (int i = 0; i < 200; ++i) {
      const Eigen::Quaterniond q = RandomRotation(rng);
      const Eigen::Vector3d a = ToEuler(q, order);
      EXPECT_LT(AngleBetween(FromEuler(a, order), q), 1e-12) << order.Name();
    }
    // Gimbal lock: the middle angle at its limit.
    const bool proper = order.axes[0] == order.axes[2];
    for (double b : proper ? std::vector<double>{0.0, kPi} : std::vector<double>{kPi / 2, -kPi / 2}) {
      const Eigen::Quaterniond q = FromEuler({0.3, b, -0.4}, order);
      EXPECT_LT(AngleBetween(FromEuler(ToEuler(q, order), order), q), 1e-9) << order.Name() << " b=" << b;
    }
  }
}

TEST(Rotation, EulerConventionIsBvhs) {
  // "ZXY" composes Rz * Rx * Ry and returns (z, x, y) angles.
  const EulerOrder zxy = *ParseEulerOrder("ZXY");
  const Eigen::Quaterniond q = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY());
  const Eigen::Vector3d a = ToEuler(q, zxy);
  EXPECT_NEAR(a[0], 0.1, 1e-14);
  EXPECT_NEAR(a[1], 0.2, 1e-14);
  EXPECT_NEAR(a[2], 0.3, 1e-14);
  EXPECT_EQ(zxy.Name(), "ZXY");
  EXPECT_FALSE(ParseEulerOrder("XXY"));
  EXPECT_FALSE(ParseEulerOrder("XY"));
  EXPECT_FALSE(ParseEulerOrder("ABC"));
  EXPECT_TRUE(ParseEulerOrder("zyz"));
}

TEST(Rotation, RotationVectorRoundTrip) {
  std::mt19937 rng(2);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Quaterniond q = RandomRotation(rng);
    const Eigen::Vector3d v = ToRotationVector(q);
    EXPECT_LE(v.norm(), kPi + 1e-12);
    EXPECT_LT(AngleBetween(FromRotationVector(v), q), 1e-12);
  }
  EXPECT_EQ(ToRotationVector(Eigen::Quaterniond::Identity()), Eigen::Vector3d::Zero());
  EXPECT_NEAR(AngleBetween(Eigen::Quaterniond::Identity(),
                           Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()))),
              0.5, 1e-15);
}

TEST(Rotation, LocalGlobalRoundTrip) {
  const Skeleton s = Skeleton::Build(2);
  std::mt19937 rng(3);
  Pose pose = Pose::Identity(s.num_joints());
  for (auto& q : pose.rotations) q = RandomRotation(rng);
  const auto global = GlobalRotations(s, pose);
  // G of a child = G of its parent times its local rotation.
  const int elbow = s.JointIndex("r_elbow");
  EXPECT_LT(AngleBetween(global[elbow], global[s.joints()[elbow].parent] * pose.rotations[elbow]), 1e-12);
  const auto local = LocalRotations(s, global);
  for (int j = 0; j < s.num_joints(); ++j) EXPECT_LT(AngleBetween(local[j], pose.rotations[j]), 1e-12);
  // Global rotations are the rotation part of forward kinematics.
  const Body body(s);
  std::vector<Rigid> world;
  SegmentTransforms(body, pose, &world);
  for (int j = 0; j < s.num_joints(); ++j) EXPECT_LT(AngleBetween(world[j].rotation, global[j]), 1e-12);
}

}  // namespace
}  // namespace hanimcap::hanim
