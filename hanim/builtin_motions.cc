#include "hanim/builtin_motions.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "hanim/rotation.h"

namespace hanim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

int FrameCount(double seconds, double fps) {
  if (!(seconds > 0) || !(fps > 0)) throw std::invalid_argument("motion length and frame rate must be positive");
  return std::max(1, static_cast<int>(std::lround(seconds * fps)));
}

// Sets joint `name`'s rotation if the skeleton has it.
void Rotate(const Skeleton& s, Pose* pose, const char* name, const Eigen::Quaterniond& q) {
  const int j = s.JointIndex(name);
  if (j >= 0) pose->rotations[j] = q;
}

Eigen::Quaterniond About(int axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)));
}

// How far each joint may turn about its own x, y and z axes in the range-of-motion sweep, in
// degrees as (min, max) per axis, for the right side. H-Anim's frame: +x to the subject's left, +y up, +z forward;
// a positive x rotation swings a hanging limb backwards.
struct Range {
  const char* joint_suffix;
  double lo[3];
  double hi[3];
};

constexpr Range kRanges[] = {
    {"hip", {-90, -30, -40}, {20, 30, 15}},
    {"knee", {0, 0, 0}, {110, 0, 0}},
    {"ankle", {-30, -15, -10}, {20, 15, 10}},
    {"shoulder", {-120, -60, -90}, {40, 60, 20}},
    {"elbow", {-130, -70, 0}, {0, 70, 0}},
    {"wrist", {-60, -10, -25}, {60, 10, 25}},
    {"skullbase", {-40, -60, -30}, {30, 60, 30}},
};

const Range* RangeOf(const std::string& name) {
  for (const Range& r : kRanges) {
    const std::string suffix = r.joint_suffix;
    if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) return &r;
  }
  return nullptr;
}

// Left-side joints mirror right-side ones: a mirror in x flips the sign of y and z rotations.
double Mirrored(const std::string& name, int axis, double angle) {
  return (name.rfind("l_", 0) == 0 && axis != 0) ? -angle : angle;
}

}  // namespace

Motion HoldMotion(const Skeleton& skeleton, double seconds, double fps) {
  Motion m;
  m.loa = skeleton.loa();
  m.table = skeleton.table();
  m.fps = fps;
  const int n = FrameCount(seconds, fps);
  m.t_ns = FrameTimes(n, fps);
  m.frames.assign(n, Pose::Identity(skeleton.num_joints()));
  return m;
}

Motion WaveMotion(const Skeleton& skeleton, double seconds, double fps) {
  Motion m = HoldMotion(skeleton, seconds, fps);
  for (int f = 0; f < m.num_frames(); ++f) {
    const double t = m.t_ns[f] * 1e-9;
    // Raise the arm over one second, then wave at 1.5 Hz.
    const double raise = std::min(1.0, t) * (0.5 - 0.5 * std::cos(std::min(1.0, t) * std::numbers::pi));
    const double wave = std::sin(2 * std::numbers::pi * 1.5 * t) * std::min(1.0, t);
    Pose& p = m.frames[f];
    Rotate(skeleton, &p, "r_shoulder", About(2, -150 * kDeg * raise));
    Rotate(skeleton, &p, "r_elbow", About(2, (25 * wave - 20 * raise) * kDeg));
    Rotate(skeleton, &p, "skullbase", About(1, -20 * kDeg * raise) * About(0, 5 * kDeg * wave));
    Rotate(skeleton, &p, "HumanoidRoot", About(1, 10 * kDeg * std::sin(0.5 * t)));
    p.root_translation.y() = -0.01 * raise;
  }
  return m;
}

Motion RangeOfMotion(const Skeleton& skeleton, double seconds_per_joint, double fps) {
  std::vector<int> moving;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (RangeOf(skeleton.joints()[j].name) != nullptr) moving.push_back(j);
  }
  if (moving.empty()) moving.push_back(0);  // LOA 0: turn the whole body
  Motion m = HoldMotion(skeleton, seconds_per_joint * moving.size(), fps);
  for (int f = 0; f < m.num_frames(); ++f) {
    const double u = m.t_ns[f] * 1e-9 / seconds_per_joint;
    const size_t which = std::min(moving.size() - 1, static_cast<size_t>(u));
    const int j = moving[which];
    const double phase = u - which;  // 0..1 within this joint's turn: x, then y, then z
    const int axis = std::min(2, static_cast<int>(phase * 3));
    const double s = std::sin((phase * 3 - axis) * 2 * std::numbers::pi);  // 0 -> hi -> 0 -> lo -> 0
    const std::string& name = skeleton.joints()[j].name;
    const Range* r = RangeOf(name);
    const double lo = r ? r->lo[axis] : -45;
    const double hi = r ? r->hi[axis] : 45;
    const double angle = (s >= 0 ? hi * s : -lo * s) * kDeg;
    m.frames[f].rotations[j] = About(axis, Mirrored(name, axis, angle));
  }
  return m;
}

std::vector<std::string> BuiltinMotionNames() { return {"hold", "wave", "rom"}; }

Motion BuiltinMotion(const std::string& name, const Skeleton& skeleton, double seconds, double fps) {
  if (name == "hold") return HoldMotion(skeleton, seconds, fps);
  if (name == "wave") return WaveMotion(skeleton, seconds, fps);
  if (name == "rom") {
    int joints = 0;
    for (const Joint& j : skeleton.joints()) joints += RangeOf(j.name) != nullptr;
    return RangeOfMotion(skeleton, seconds / std::max(1, joints), fps);
  }
  throw std::invalid_argument("unknown built-in motion '" + name + "' (known: hold, wave, rom)");
}

}  // namespace hanim
