#include "solve/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <stdexcept>
#include <string>

#include "capture/frame_sync.h"
#include "hanim/rotation.h"
#include "hanim/skeleton.h"
#include "util/option_check.h"

namespace hanimcap::solve {
namespace {

constexpr double kDegPerRad = 180 / std::numbers::pi;

void CheckFits(const hanim::Body& body, const hanim::Motion& motion, const std::string& which) {
  try {
    if (motion.table != body.skeleton().table())
      throw std::invalid_argument("motion and body use different annex tables");
    hanim::CheckMotion(motion, body.skeleton());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("EvaluateMotion: " + which + ": " + e.what());
  }
}

// Each LOA 1 joint's index in `skeleton` and its LOA 1 parent's (-1 for the root).
struct JointMap {
  std::vector<int> joint, parent;
};

JointMap MapLoa1(const hanim::Skeleton& loa1, const hanim::Skeleton& skeleton, const std::string& which) {
  JointMap m;
  for (const hanim::Joint& j : loa1.joints()) {
    const int index = skeleton.JointIndex(j.name);
    if (index < 0)
      throw std::invalid_argument("EvaluateMotion: " + which + ": the LOA " + std::to_string(skeleton.loa()) +
                                  " skeleton lacks the LOA 1 joint " + j.name + "; evaluate motions of LOA 1 or more");
    m.joint.push_back(index);
    m.parent.push_back(j.parent < 0 ? -1 : skeleton.JointIndex(loa1.joints()[j.parent].name));
  }
  return m;
}

struct FramePose {
  std::vector<Eigen::Vector3d> centers;       // per LOA 1 joint, world
  std::vector<Eigen::Quaterniond> rotations;  // per LOA 1 joint, relative to its LOA 1 parent
};

FramePose Evaluate(const hanim::Body& body, const hanim::Pose& pose, const JointMap& map) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(body, pose, &world);
  const std::vector<Eigen::Vector3d> centers = hanim::JointPositions(body, world);
  const std::vector<Eigen::Quaterniond> global = hanim::GlobalRotations(body.skeleton(), pose);
  FramePose out;
  for (size_t k = 0; k < map.joint.size(); ++k) {
    out.centers.push_back(centers[map.joint[k]]);
    out.rotations.push_back(map.parent[k] < 0 ? global[map.joint[k]]
                                              : global[map.parent[k]].conjugate() * global[map.joint[k]]);
  }
  return out;
}

// Index of the truth frame nearest to t, or -1 when none is within the tolerance.
int NearestFrame(const std::vector<int64_t>& t_ns, int64_t t, int64_t tolerance) {
  const auto it = std::lower_bound(t_ns.begin(), t_ns.end(), t);
  int best = -1;
  int64_t distance = 0;
  for (auto c = it == t_ns.begin() ? it : it - 1; c != t_ns.end() && c <= it; ++c) {
    const int64_t d = std::llabs(*c - t);
    if (best < 0 || d < distance) {
      best = static_cast<int>(c - t_ns.begin());
      distance = d;
    }
  }
  return best >= 0 && distance <= tolerance ? best : -1;
}

std::string TimeRange(const hanim::Motion& m) {
  if (m.t_ns.empty()) return "no frames";
  return std::to_string(m.t_ns.front()) + " .. " + std::to_string(m.t_ns.back()) + " ns";
}

}  // namespace

void EvaluationOptions::Check() const {
  util::CheckOption(time_tolerance_ns >= 0, "EvaluationOptions::time_tolerance_ns", time_tolerance_ns,
                    "must not be negative (0: half the truth's frame period)");
}

MotionError EvaluateMotion(const hanim::Body& truth_body, const hanim::Motion& truth, const hanim::Body& est_body,
                           const hanim::Motion& estimate, const EvaluationOptions& options) {
  options.Check();
  CheckFits(truth_body, truth, "truth");
  CheckFits(est_body, estimate, "estimate");
  const hanim::Skeleton loa1 = hanim::Skeleton::Build(1, truth.table);
  const JointMap truth_map = MapLoa1(loa1, truth_body.skeleton(), "truth");
  const JointMap est_map = MapLoa1(loa1, est_body.skeleton(), "estimate");
  const int64_t tolerance =
      options.time_tolerance_ns > 0 ? options.time_tolerance_ns : capture::HalfFramePeriodNs(truth.fps);

  const size_t n = loa1.joints().size();
  std::vector<double> distance_sum(n, 0.0), angle_sq_sum(n, 0.0);
  MotionError error;
  for (int f = 0; f < estimate.num_frames(); ++f) {
    const int t = NearestFrame(truth.t_ns, estimate.t_ns[f], tolerance);
    if (t < 0) {
      ++error.unmatched_frames;
      continue;
    }
    ++error.frames;
    const FramePose a = Evaluate(truth_body, truth.frames[t], truth_map);
    const FramePose b = Evaluate(est_body, estimate.frames[f], est_map);
    for (size_t k = 0; k < n; ++k) {
      distance_sum[k] += (a.centers[k] - b.centers[k]).norm();
      const double angle = hanim::AngleBetween(a.rotations[k], b.rotations[k]);
      angle_sq_sum[k] += angle * angle;
    }
  }
  if (error.frames == 0)
    throw std::invalid_argument("EvaluateMotion: no estimate frame is within " + std::to_string(tolerance) +
                                " ns of a truth frame (estimate " + TimeRange(estimate) + ", truth " +
                                TimeRange(truth) + "); both must count time from the same start");

  double distance_total = 0, angle_sq_total = 0;
  for (size_t k = 0; k < n; ++k) {
    error.per_joint.push_back({loa1.joints()[k].name, 1e3 * distance_sum[k] / error.frames,
                               kDegPerRad * std::sqrt(angle_sq_sum[k] / error.frames)});
    distance_total += distance_sum[k];
    angle_sq_total += angle_sq_sum[k];
  }
  const double samples = static_cast<double>(error.frames) * static_cast<double>(n);
  error.mpjpe_mm = 1e3 * distance_total / samples;
  error.joint_angle_rmse_deg = kDegPerRad * std::sqrt(angle_sq_total / samples);
  return error;
}

}  // namespace hanimcap::solve
