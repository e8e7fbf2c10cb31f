// Rotation conversions: axis-angle, quaternion, Euler angles in any axis order, and local <-> global
// joint rotations.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hanim/pose.h"
#include "hanim/skeleton.h"

namespace hanimcap::hanim {

// Euler axis order as the composition R = R_axes[0](a0) * R_axes[1](a1) * R_axes[2](a2), which is
// how BVH reads a channel list ("ZXY" means Rz * Rx * Ry). All twelve orders are supported: the six
// Tait-Bryan ones (three distinct axes) and the six proper Euler ones (first axis = last axis).
struct EulerOrder {
  std::array<int, 3> axes{2, 0, 1};  // 0 = X, 1 = Y, 2 = Z

  std::string Name() const;  // e.g. "ZXY"
  bool operator==(const EulerOrder&) const = default;
};

// Parses "XYZ", "zxy", "ZYZ", ...; nullopt for anything else.
std::optional<EulerOrder> ParseEulerOrder(std::string_view name);
std::vector<EulerOrder> AllEulerOrders();

Eigen::Quaterniond FromEuler(const Eigen::Vector3d& angles, EulerOrder order);
// Angles with the middle one in [-pi/2, pi/2] (Tait-Bryan) or [0, pi] (proper Euler), the others in
// (-pi, pi]. At gimbal lock the third angle is set to zero.
Eigen::Vector3d ToEuler(const Eigen::Quaterniond& q, EulerOrder order);

// Rotation vector (axis * angle, angle in [0, pi]).
Eigen::Vector3d ToRotationVector(const Eigen::Quaterniond& q);
Eigen::Quaterniond FromRotationVector(const Eigen::Vector3d& v);

// Geodesic angle between two rotations, in [0, pi].
double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// Global orientation of each segment (G_j = G_parent * R_j), and back (R_j = G_parent^-1 * G_j).
std::vector<Eigen::Quaterniond> GlobalRotations(const Skeleton& skeleton, const Pose& pose);
std::vector<Eigen::Quaterniond> LocalRotations(const Skeleton& skeleton, const std::vector<Eigen::Quaterniond>& global);

}  // namespace hanimcap::hanim
