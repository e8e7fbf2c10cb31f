#include "hanim/rotation.h"

#include <cctype>
#include <cmath>

namespace hanimcap::hanim {
namespace {

Eigen::Vector3d Axis(int a) { return Eigen::Vector3d::Unit(a); }

}  // namespace

std::string EulerOrder::Name() const {
  std::string s;
  for (int a : axes) s += static_cast<char>('X' + a);
  return s;
}

std::optional<EulerOrder> ParseEulerOrder(std::string_view name) {
  if (name.size() != 3) return std::nullopt;
  EulerOrder order;
  for (int i = 0; i < 3; ++i) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(name[i])));
    if (c < 'X' || c > 'Z') return std::nullopt;
    order.axes[i] = c - 'X';
  }
  const auto& a = order.axes;
  const bool tait_bryan = a[0] != a[1] && a[1] != a[2] && a[0] != a[2];
  const bool proper = a[0] == a[2] && a[0] != a[1];
  if (!tait_bryan && !proper) return std::nullopt;
  return order;
}

std::vector<EulerOrder> AllEulerOrders() {
  std::vector<EulerOrder> out;
  for (const char* n : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"}) {
    out.push_back(*ParseEulerOrder(n));
  }
  return out;
}

Eigen::Quaterniond FromEuler(const Eigen::Vector3d& angles, EulerOrder order) {
  return Eigen::AngleAxisd(angles[0], Axis(order.axes[0])) * Eigen::AngleAxisd(angles[1], Axis(order.axes[1])) *
         Eigen::AngleAxisd(angles[2], Axis(order.axes[2]));
}

Eigen::Vector3d ToEuler(const Eigen::Quaterniond& q, EulerOrder order) {
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  const int i = order.axes[0];
  const int j = order.axes[1];
  if (order.axes[2] != i) {
    // Tait-Bryan: R = R_i(a) R_j(b) R_k(c). s = +1 when (i, j, k) is a cyclic permutation of XYZ.
    const int k = order.axes[2];
    const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
    const double cb = std::hypot(R(i, i), R(i, j));
    const double b = std::atan2(s * R(i, k), cb);
    if (cb > 1e-12) {
      return {std::atan2(-s * R(j, k), R(k, k)), b, std::atan2(-s * R(i, j), R(i, i))};
    }
    return {std::atan2(s * R(k, j), R(j, j)), b, 0.0};
  }
  // Proper Euler: R = R_i(a) R_j(b) R_i(c), k the remaining axis.
  const int k = 3 - i - j;
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sb = std::hypot(R(i, j), R(i, k));
  const double b = std::atan2(sb, R(i, i));
  if (sb > 1e-12) {
    return {std::atan2(R(j, i), -s * R(k, i)), b, std::atan2(R(i, j), s * R(i, k))};
  }
  // b = 0 or pi: only a + c (or a - c) is determined; put it all in a. R_j(b) leaves axis j alone
  // either way, so column j of R is R_i(a) e_j.
  return {std::atan2(s * R(k, j), R(j, j)), b, 0.0};
}

Eigen::Vector3d ToRotationVector(const Eigen::Quaterniond& q) {
  Eigen::Quaterniond u = q.normalized();
  if (u.w() < 0) u.coeffs() = -u.coeffs();
  const double sin_half = u.vec().norm();
  if (sin_half < 1e-300) return Eigen::Vector3d::Zero();
  const double angle = 2.0 * std::atan2(sin_half, u.w());
  return u.vec() * (angle / sin_half);
}

Eigen::Quaterniond FromRotationVector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-300) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return ToRotationVector(a.conjugate() * b).norm();
}

std::vector<Eigen::Quaterniond> GlobalRotations(const Skeleton& skeleton, const Pose& pose) {
  std::vector<Eigen::Quaterniond> g(skeleton.num_joints());
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const int p = skeleton.joints()[j].parent;
    g[j] = p < 0 ? pose.rotations[j] : g[p] * pose.rotations[j];
  }
  return g;
}

std::vector<Eigen::Quaterniond> LocalRotations(const Skeleton& skeleton,
                                               const std::vector<Eigen::Quaterniond>& global) {
  std::vector<Eigen::Quaterniond> r(skeleton.num_joints());
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const int p = skeleton.joints()[j].parent;
    r[j] = p < 0 ? global[j] : global[p].conjugate() * global[j];
  }
  return r;
}

}  // namespace hanimcap::hanim
