// Soft anatomical joint limits for the pose solver: per joint a box on its rotation's Euler angles,
// free inside, a residual growing at a chosen sigma outside. They decide only what the tags leave
// open (a knee whose shank tags are hidden bends forward, not backward); where tags see a joint,
// their residuals outweigh a limit by orders of magnitude.
//
// The angles are those of R = Rx(x) * Rz(z) * Ry(y) (hanim::EulerOrder "XZY") in the joint's
// parent frame, hanim's axes: +x to the subject's left, +y up (along the limbs as they hang), +z
// forward. Flexion/extension comes first (x), the bone's twist last (y), and the middle angle
// (abduction/adduction, z) stays well inside +-90 deg for every limited joint, away from the
// decomposition's gimbal lock.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hanim/skeleton.h"

namespace hanimcap::solve {

struct JointLimit {
  int joint = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  // radians, per axis x, y, z (the Euler angles above)
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();
};

// The limits of the joints of `skeleton` that have one (H-Anim 1.1 names; left-side joints mirror the
// right-side ranges). Ranges are generous anatomical ones that contain the built-in motions'
// (hanim/builtin_motions.h) except WaveMotion's elbow, which it turns about z by up to 45 deg (the
// elbow has no such axis: a real forearm does that by a shoulder twist). The shoulder and the
// HumanoidRoot have none: the shoulder reaches nearly the whole sphere, where any Euler box would
// put its singularity inside the range, and the root is the whole body's orientation.
std::vector<JointLimit> DefaultJointLimits(const hanim::Skeleton& skeleton);

// Euler angles (x, y, z) of R = Rx(x) * Rz(z) * Ry(y), templated for ceres::Jet. The middle angle is
// taken by atan2 rather than asin, which has no derivative at +-90 deg.
template <typename T>
Eigen::Matrix<T, 3, 1> EulerXZY(const Eigen::Quaternion<T>& q) {
  using std::atan2;
  using std::sqrt;
  const Eigen::Matrix<T, 3, 3> R = q.toRotationMatrix();
  Eigen::Matrix<T, 3, 1> a;
  a[0] = atan2(R(2, 1), R(1, 1));
  a[1] = atan2(R(0, 2), R(0, 0));
  a[2] = atan2(-R(0, 1), sqrt(R(0, 0) * R(0, 0) + R(0, 2) * R(0, 2)));
  return a;
}

// The residual of one joint's limit: per axis, how far its angle lies outside [lo, hi], divided by
// sigma; zero inside. Quaternion in Eigen's storage order (x, y, z, w).
struct JointLimitCost {
  JointLimit limit;
  double sigma_rad = 0.05;

  template <typename T>
  bool operator()(const T* quaternion, T* residuals) const {
    const Eigen::Matrix<T, 3, 1> a = EulerXZY(Eigen::Quaternion<T>(Eigen::Map<const Eigen::Quaternion<T>>(quaternion)));
    for (int i = 0; i < 3; ++i) {
      const T lo(limit.lo[i]), hi(limit.hi[i]);
      residuals[i] = (a[i] > hi ? a[i] - hi : a[i] < lo ? a[i] - lo : T(0)) / T(sigma_rad);
    }
    return true;
  }
};

// How far `rotation` lies outside `limit`, per axis in radians (0 inside), signed as the residual.
Eigen::Vector3d LimitExcess(const JointLimit& limit, const Eigen::Quaterniond& rotation);

}  // namespace hanimcap::solve
