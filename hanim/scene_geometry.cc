#include "hanim/scene_geometry.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hanim/rotation.h"

namespace hanimcap::hanim::scene {
namespace {

// Bones are thin cylinders: thick enough to see on a whole-body view, thin enough that a finger
// bone does not swallow its neighbours.
constexpr double kMaxBoneRadius = 0.012;
constexpr double kMinBoneRadius = 0.0015;
constexpr double kBoneRadiusPerLength = 0.2;
constexpr double kJointRadiusPerBoneRadius = 1.4;
constexpr double kSiteRadius = 0.006;
// Shorter bones than this (a child on its parent's centre) have no direction: draw nothing.
constexpr double kMinBoneLength = 1e-9;
constexpr int kRoundedDigits = 10;

std::string ToChars(double v, bool exact) {
  if (!std::isfinite(v)) throw std::invalid_argument("scene: cannot write the non-finite number " + std::to_string(v));
  if (v == 0) return "0";  // also turns -0 into 0
  char buffer[64];
  const auto result =
      exact ? std::to_chars(buffer, buffer + sizeof(buffer), v)
            : std::to_chars(buffer, buffer + sizeof(buffer), v, std::chars_format::general, kRoundedDigits);
  return std::string(buffer, result.ptr);
}

std::string Join3(const Eigen::Vector3d& v, bool exact) {
  return ToChars(v.x(), exact) + " " + ToChars(v.y(), exact) + " " + ToChars(v.z(), exact);
}

double BoneRadius(double length) { return std::clamp(kBoneRadiusPerLength * length, kMinBoneRadius, kMaxBoneRadius); }

Finish BoneFinish(const std::string& joint_name) {
  if (joint_name.rfind("l_", 0) == 0) return Finish::kBoneLeft;
  if (joint_name.rfind("r_", 0) == 0) return Finish::kBoneRight;
  return Finish::kBoneCentre;
}

// The points a segment's bones run to from its joint centre.
std::vector<Eigen::Vector3d> BoneEnds(const Body& body, int joint) {
  const Skeleton& skeleton = body.skeleton();
  std::vector<Eigen::Vector3d> ends;
  for (int child : skeleton.Children(joint)) ends.push_back(body.center(child));
  if (!ends.empty()) return ends;
  double farthest = -1;
  for (int s : skeleton.SitesOf(joint)) {
    const double d = (body.site(s) - body.center(joint)).norm();
    if (d > farthest) {
      farthest = d;
      ends = {body.site(s)};
    }
  }
  return ends;
}

// Appends `item` to a list, after `separator` unless the list is empty.
void Append(std::string* list, const std::string& item, const char* separator) {
  if (!list->empty()) *list += separator;
  *list += item;
}

std::string KeyOf(const std::string& info) { return info.substr(0, info.find('=')); }

}  // namespace

std::string Exact(double v) { return ToChars(v, true); }
std::string Exact(const Eigen::Vector3d& v) { return Join3(v, true); }
std::string Rounded(double v) { return ToChars(v, false); }
std::string Rounded(const Eigen::Vector3d& v) { return Join3(v, false); }

std::string AxisAngle(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d v = ToRotationVector(q);
  const double angle = v.norm();
  if (angle == 0) return "0 0 1 0";
  return Rounded(Eigen::Vector3d(v / angle)) + " " + Rounded(angle);
}

std::string SafeName(std::string_view name) {
  if (name.empty()) return "humanoid";
  std::string out;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    out += ok ? c : '_';
  }
  if ((out[0] >= '0' && out[0] <= '9') || out[0] == '-') out.insert(out.begin(), '_');
  return out;
}

std::string DefName(const SceneOptions& options, std::string_view node) {
  return SafeName(options.humanoid_name) + "_" + SafeName(node);
}

std::string Quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string MfString(const std::vector<std::string>& strings) {
  std::string out;
  for (const std::string& s : strings) Append(&out, Quote(s), " ");
  return out;
}

std::vector<std::string> HumanoidInfo(const Body& body, const SceneOptions& options) {
  std::vector<std::string> info = options.info;
  const std::vector<std::string> defaults = {"height=" + Rounded(body.Height())};
  for (const std::string& d : defaults) {
    const bool given =
        std::any_of(info.begin(), info.end(), [&](const std::string& i) { return KeyOf(i) == KeyOf(d); });
    if (!given) info.push_back(d);
  }
  return info;
}

const char* FinishName(Finish finish) {
  switch (finish) {
    case Finish::kBoneCentre:
      return "BoneCentre";
    case Finish::kBoneLeft:
      return "BoneLeft";
    case Finish::kBoneRight:
      return "BoneRight";
    case Finish::kJoint:
      return "Joint";
    case Finish::kSite:
      return "Site";
  }
  return "Unknown";
}

Eigen::Vector3d DiffuseColor(Finish finish) {
  switch (finish) {
    case Finish::kBoneCentre:
      return {0.8, 0.8, 0.75};
    case Finish::kBoneLeft:
      return {0.35, 0.55, 0.9};
    case Finish::kBoneRight:
      return {0.9, 0.45, 0.35};
    case Finish::kJoint:
      return {0.95, 0.85, 0.3};
    case Finish::kSite:
      return {0.2, 0.85, 0.4};
  }
  return {1, 1, 1};
}

std::vector<Primitive> SegmentShapes(const Body& body, int joint) {
  const Eigen::Vector3d& center = body.center(joint);
  const Finish finish = BoneFinish(body.skeleton().joints()[joint].name);
  std::vector<Primitive> shapes;
  double widest = kMinBoneRadius;
  for (const Eigen::Vector3d& end : BoneEnds(body, joint)) {
    const Eigen::Vector3d d = end - center;
    const double length = d.norm();
    if (length < kMinBoneLength) continue;
    Primitive bone;
    bone.kind = Primitive::kCylinder;
    bone.translation = 0.5 * (center + end);
    bone.rotation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitY(), d);
    bone.radius = BoneRadius(length);
    bone.height = length;
    bone.finish = finish;
    widest = std::max(widest, bone.radius);
    shapes.push_back(bone);
  }
  Primitive ball;
  ball.translation = center;
  ball.radius = kJointRadiusPerBoneRadius * widest;
  ball.finish = Finish::kJoint;
  shapes.push_back(ball);
  return shapes;
}

Primitive SiteMarker() {
  Primitive marker;
  marker.radius = kSiteRadius;
  marker.finish = Finish::kSite;
  return marker;
}

View FrontView(const Body& body) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Eigen::Vector3d low(inf, inf, inf), high(-inf, -inf, -inf);
  for (const auto* points : {&body.centers(), &body.sites()}) {
    for (const Eigen::Vector3d& p : *points) {
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
    }
  }
  View view;
  view.center = 0.5 * (low + high);
  // Fit the taller of height and width with a 20% margin, from in front of the nearest point.
  const double extent = std::max(high.y() - low.y(), high.x() - low.x());
  const double distance = 0.6 * extent / std::tan(0.5 * view.field_of_view) + (high.z() - view.center.z());
  view.position = view.center + Eigen::Vector3d(0, 0, distance);
  return view;
}

void CheckSceneMotion(const Body& body, const Motion* motion) {
  if (motion != nullptr) CheckMotion(*motion, body.skeleton());
}

bool IsIdentity(const Eigen::Quaterniond& q) { return ToRotationVector(q).norm() < 1e-12; }

Pose StillPose(const Body& body, const Motion* motion) {
  if (motion == nullptr || motion->frames.empty()) return Pose::Identity(body.num_joints());
  return motion->frames.front();
}

Animation MakeAnimation(const Motion& motion) {
  Animation a;
  const int n = motion.num_frames();
  if (n < 2) return a;
  const int64_t t0 = motion.t_ns.front();
  const double span = static_cast<double>(motion.t_ns.back() - t0);
  a.cycle_interval = span / 1e9;  // division rounds once: 1e8 ns gives exactly 0.1 s
  for (int f = 0; f < n; ++f) a.keys.push_back(static_cast<double>(motion.t_ns[f] - t0) / span);
  const int joints = static_cast<int>(motion.frames.front().rotations.size());
  for (int j = 0; j < joints; ++j) {
    const bool moves = std::any_of(motion.frames.begin(), motion.frames.end(),
                                   [j](const Pose& p) { return !IsIdentity(p.rotations[j]); });
    if (moves) a.joints.push_back(j);
  }
  a.root_translates = std::any_of(motion.frames.begin(), motion.frames.end(),
                                  [](const Pose& p) { return p.root_translation != Eigen::Vector3d::Zero(); });
  return a;
}

std::string Keys(const Animation& animation) {
  std::string out;
  for (double k : animation.keys) Append(&out, Exact(k), " ");
  return out;
}

std::string RotationKeyValues(const Motion& motion, int joint) {
  std::string out;
  for (const Pose& p : motion.frames) Append(&out, AxisAngle(p.rotations[joint]), ", ");
  return out;
}

std::string TranslationKeyValues(const Motion& motion) {
  std::string out;
  for (const Pose& p : motion.frames) Append(&out, Exact(p.root_translation), ", ");
  return out;
}

}  // namespace hanimcap::hanim::scene
