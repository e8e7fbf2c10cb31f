#include "hanim/builtin_motions.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "hanim/body.h"
#include "hanim/rotation.h"

namespace hanimcap::hanim {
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
    {"hip", {-90, -30, -40}, {20, 30, 15}},       {"knee", {0, 0, 0}, {110, 0, 0}},
    {"ankle", {-30, -15, -10}, {20, 15, 10}},     {"shoulder", {-120, -60, -90}, {40, 60, 20}},
    {"elbow", {-130, -70, 0}, {0, 70, 0}},        {"wrist", {-60, -10, -25}, {60, 10, 25}},
    {"skullbase", {-40, -60, -30}, {30, 60, 30}},
};

const Range* RangeOf(const std::string& name) {
  for (const Range& r : kRanges) {
    const std::string suffix = r.joint_suffix;
    if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      return &r;
  }
  return nullptr;
}

// Left-side joints mirror right-side ones: a mirror in x flips the sign of y and z rotations.
double Mirrored(const std::string& name, int axis, double angle) {
  return (name.rfind("l_", 0) == 0 && axis != 0) ? -angle : angle;
}

// Moves the body vertically so that its lowest foot point touches the floor as it does at rest.
void PlantFeet(const Body& body, Pose* pose) {
  const auto lowest = [&](const Pose& p) {
    std::vector<Rigid> world;
    SegmentTransforms(body, p, &world);
    double low = std::numeric_limits<double>::infinity();
    for (const auto& s : SitePositions(body, world)) low = std::min(low, s.y());
    return low;
  };
  pose->root_translation.y() += lowest(Pose::Identity(body.num_joints())) - lowest(*pose);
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

Motion WalkMotion(const Skeleton& skeleton, double seconds, double fps) {
  const Body body(skeleton);
  Motion m = HoldMotion(skeleton, seconds, fps);
  constexpr double kRadius = 0.7, kSpeed = 0.9, kStride = 1.1;  // metres, m/s, seconds per gait cycle
  for (int f = 0; f < m.num_frames(); ++f) {
    const double t = m.t_ns[f] * 1e-9;
    const double phase = 2 * std::numbers::pi * t / kStride;  // 0: left heel strike
    const double heading = kSpeed * t / kRadius;
    Pose& p = m.frames[f];
    for (int side = 0; side < 2; ++side) {
      const double ph = phase + side * std::numbers::pi;  // the right leg half a cycle later
      const char* hip = side ? "r_hip" : "l_hip";
      const char* knee = side ? "r_knee" : "l_knee";
      const char* ankle = side ? "r_ankle" : "l_ankle";
      const char* shoulder = side ? "l_shoulder" : "r_shoulder";  // arms swing against the legs
      const char* elbow = side ? "l_elbow" : "r_elbow";
      Rotate(skeleton, &p, hip, About(0, -25 * kDeg * std::cos(ph)));
      // The knee bends most in swing (the second half of each leg's cycle).
      const double swing = std::max(0.0, -std::sin(ph));
      Rotate(skeleton, &p, knee, About(0, (5 + 55 * swing * swing) * kDeg));
      Rotate(skeleton, &p, ankle, About(0, 10 * kDeg * std::sin(ph)));
      Rotate(skeleton, &p, shoulder, About(0, -20 * kDeg * std::cos(ph)));
      Rotate(skeleton, &p, elbow, About(0, -15 * kDeg));
    }
    Rotate(skeleton, &p, "vl5", About(1, 6 * kDeg * std::cos(phase)));
    Rotate(skeleton, &p, "skullbase", About(1, -6 * kDeg * std::cos(phase)));
    // Along a circle through the start point, facing the direction of travel: facing d = (sin h,
    // 0, cos h) after turning h about +y, the root centre moves by r (1 - cos h, 0, sin h).
    p.rotations[0] = About(1, heading);
    p.root_translation = Eigen::Vector3d(kRadius * (1 - std::cos(heading)), 0, kRadius * std::sin(heading));
    PlantFeet(body, &p);
  }
  return m;
}

Motion SquatMotion(const Skeleton& skeleton, double seconds, double fps) {
  const Body body(skeleton);
  Motion m = HoldMotion(skeleton, seconds, fps);
  for (int f = 0; f < m.num_frames(); ++f) {
    const double t = m.t_ns[f] * 1e-9;
    const double depth = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * t / 2.5);  // 0 standing, 1 bottom
    Pose& p = m.frames[f];
    for (const char* hip : {"l_hip", "r_hip"}) Rotate(skeleton, &p, hip, About(0, -95 * kDeg * depth));
    for (const char* knee : {"l_knee", "r_knee"}) Rotate(skeleton, &p, knee, About(0, 105 * kDeg * depth));
    for (const char* ankle : {"l_ankle", "r_ankle"}) Rotate(skeleton, &p, ankle, About(0, -25 * kDeg * depth));
    Rotate(skeleton, &p, "vl5", About(0, -20 * kDeg * depth));
    Rotate(skeleton, &p, "skullbase", About(0, 10 * kDeg * depth));
    // Arms forward for balance.
    for (const char* shoulder : {"l_shoulder", "r_shoulder"})
      Rotate(skeleton, &p, shoulder, About(0, -80 * kDeg * depth));
    // Hips back: the pelvis moves behind the feet as the knees move forward.
    p.root_translation.z() = -0.12 * depth;
    PlantFeet(body, &p);
  }
  return m;
}

Motion ArmWavesMotion(const Skeleton& skeleton, double seconds, double fps) {
  Motion m = HoldMotion(skeleton, seconds, fps);
  for (int f = 0; f < m.num_frames(); ++f) {
    const double t = m.t_ns[f] * 1e-9;
    const double cycle = std::fmod(t, 4.0);                              // 2 s sideways, 2 s forward
    const double lift = 0.5 - 0.5 * std::cos(std::numbers::pi * cycle);  // 0 down, 1 up, twice per 4 s
    Pose& p = m.frames[f];
    if (cycle < 2.0) {
      Rotate(skeleton, &p, "l_shoulder", About(2, 160 * kDeg * lift));
      Rotate(skeleton, &p, "r_shoulder", About(2, -160 * kDeg * lift));
    } else {
      for (const char* s : {"l_shoulder", "r_shoulder"}) Rotate(skeleton, &p, s, About(0, -150 * kDeg * lift));
    }
    for (const char* e : {"l_elbow", "r_elbow"}) Rotate(skeleton, &p, e, About(0, -20 * kDeg * lift));
    for (const char* w : {"l_wrist", "r_wrist"})
      Rotate(skeleton, &p, w, About(0, 15 * kDeg * std::sin(2 * std::numbers::pi * t)));
  }
  return m;
}

std::vector<std::string> BuiltinMotionNames() { return {"hold", "wave", "rom", "walk", "squat", "arms"}; }

Motion BuiltinMotion(const std::string& name, const Skeleton& skeleton, double seconds, double fps) {
  if (name == "hold") return HoldMotion(skeleton, seconds, fps);
  if (name == "wave") return WaveMotion(skeleton, seconds, fps);
  if (name == "walk") return WalkMotion(skeleton, seconds, fps);
  if (name == "squat") return SquatMotion(skeleton, seconds, fps);
  if (name == "arms") return ArmWavesMotion(skeleton, seconds, fps);
  if (name == "rom") {
    int joints = 0;
    for (const Joint& j : skeleton.joints()) joints += RangeOf(j.name) != nullptr;
    return RangeOfMotion(skeleton, seconds / std::max(1, joints), fps);
  }
  std::string known;
  for (const std::string& n : BuiltinMotionNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown built-in motion '" + name + "' (known: " + known + ")");
}

}  // namespace hanimcap::hanim
