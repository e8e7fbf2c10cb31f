// A pose of an H-Anim skeleton and the rigid transforms forward kinematics produces, templated on
// the scalar so that Ceres' automatic differentiation (ceres::Jet) runs through the same code.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hanimcap::hanim {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// A rigid transform p' = rotation * p + translation.
template <typename T>
struct RigidT {
  Eigen::Quaternion<T> rotation = Eigen::Quaternion<T>::Identity();
  Vec3<T> translation = Vec3<T>::Zero();

  Vec3<T> operator*(const Vec3<T>& p) const { return rotation * p + translation; }
  RigidT operator*(const RigidT& b) const { return {rotation * b.rotation, rotation * b.translation + translation}; }
  RigidT Inverse() const {
    const Eigen::Quaternion<T> inv = rotation.conjugate();
    return {inv, -(inv * translation)};
  }
};
using Rigid = RigidT<double>;

// H-Anim semantics: the root's translation, and per joint a rotation about the joint's own centre,
// expressed in the parent's frame (identity = the default standing pose, arms down).
template <typename T>
struct PoseT {
  Vec3<T> root_translation = Vec3<T>::Zero();
  std::vector<Eigen::Quaternion<T>> rotations;  // one per joint of the skeleton, in its order

  static PoseT Identity(int num_joints) {
    PoseT p;
    p.rotations.assign(num_joints, Eigen::Quaternion<T>::Identity());
    return p;
  }
};
using Pose = PoseT<double>;

}  // namespace hanimcap::hanim
