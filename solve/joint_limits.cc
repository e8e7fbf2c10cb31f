#include "solve/joint_limits.h"

#include <numbers>
#include <string>

namespace hanimcap::solve {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Right-side (and midline) ranges in degrees, per axis x, y, z. Signs in hanim's frame: a positive
// x rotation swings a hanging limb backwards and tips an upright segment forwards; a positive z
// rotation swings the right leg or arm inwards (adduction).
struct Range {
  const char* name;  // the joint's H-Anim 1.1 name without its l_/r_ prefix
  double lo[3];
  double hi[3];
};

constexpr Range kRanges[] = {
    {"sacroiliac", {-40, -40, -30}, {40, 40, 30}},
    {"vl5", {-35, -45, -35}, {80, 45, 35}},  // trunk: extension / flexion, twist, side bend
    {"skullbase", {-60, -80, -45}, {60, 80, 45}},
    {"hip", {-130, -45, -50}, {30, 45, 30}},   // flexion is negative x, abduction negative z
    {"knee", {-5, -35, -10}, {150, 35, 10}},   // flexes one way: the shank swings back
    {"ankle", {-35, -30, -30}, {55, 30, 30}},  // dorsiflexion is negative x
    {"midtarsal", {-25, -15, -20}, {25, 15, 20}},
    {"elbow", {-150, -90, -15}, {5, 90, 15}},  // flexes one way: the forearm swings forward
    {"wrist", {-80, -20, -35}, {80, 20, 35}},
};

}  // namespace

std::vector<JointLimit> DefaultJointLimits(const hanim::Skeleton& skeleton) {
  std::vector<JointLimit> limits;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const std::string& name = skeleton.joints()[j].name;
    const bool left = name.rfind("l_", 0) == 0;
    const std::string base = (left || name.rfind("r_", 0) == 0) ? name.substr(2) : name;
    for (const Range& r : kRanges) {
      if (base != r.name) continue;
      JointLimit limit;
      limit.joint = j;
      for (int i = 0; i < 3; ++i) {
        // A mirror in x keeps x rotations and negates y and z ones.
        const bool flip = left && i != 0;
        limit.lo[i] = (flip ? -r.hi[i] : r.lo[i]) * kDeg;
        limit.hi[i] = (flip ? -r.lo[i] : r.hi[i]) * kDeg;
      }
      limits.push_back(limit);
    }
  }
  return limits;
}

Eigen::Vector3d LimitExcess(const JointLimit& limit, const Eigen::Quaterniond& rotation) {
  JointLimitCost cost{limit, 1.0};
  Eigen::Vector3d excess;
  cost(rotation.coeffs().data(), excess.data());
  return excess;
}

}  // namespace hanimcap::solve
