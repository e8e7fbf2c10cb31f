#include "solve/motion_solver.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "solve/motion_smoothing.h"
#include "solve/motion_tracker.h"
#include "util/cpu_time.h"
#include "util/option_check.h"

namespace hanimcap::solve {
namespace {

hanim::Pose Interpolate(const hanim::Pose& a, const hanim::Pose& b, double f) {
  hanim::Pose out = a;
  out.root_translation = (1 - f) * a.root_translation + f * b.root_translation;
  for (size_t j = 0; j < a.rotations.size(); ++j)
    out.rotations[j] = a.rotations[j].slerp(f, b.rotations[j]).normalized();
  return out;
}

}  // namespace

void SmoothingOptions::Check() const {
  util::CheckOption(rotation_accel_sigma_rad > 0, "SmoothingOptions::rotation_accel_sigma_rad",
                    rotation_accel_sigma_rad, "must be positive");
  util::CheckOption(translation_accel_sigma_m > 0, "SmoothingOptions::translation_accel_sigma_m",
                    translation_accel_sigma_m, "must be positive");
  util::CheckOption(window >= 3, "SmoothingOptions::window", window, "must be at least 3 frames");
}

void MotionSolveOptions::Check() const {
  solver.Check();
  init.Check();
  triangulation.Check();
  fit.Check();
  smoothing.Check();
  prediction.Check();
  util::CheckOption(lost_rms_px > 0, "MotionSolveOptions::lost_rms_px", lost_rms_px, "must be positive");
  util::CheckOption(lost_rms_mm > 0, "MotionSolveOptions::lost_rms_mm", lost_rms_mm, "must be positive");
}

const char* FrameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::kSolved:
      return "solved";
    case FrameStatus::kInitialised:
      return "initialised";
    case FrameStatus::kBridged:
      return "bridged";
  }
  return "?";
}

MotionSolution SolveMotion(const PoseSolver& solver, const std::vector<InstantObservations>& instants, double fps,
                           const MotionSolveOptions& options) {
  options.Check();
  for (size_t i = 1; i < instants.size(); ++i) {
    if (instants[i].t_ns <= instants[i - 1].t_ns) {
      throw std::invalid_argument("SolveMotion: frame " + std::to_string(instants[i].instant) +
                                  " is not later than frame " + std::to_string(instants[i - 1].instant) +
                                  "; group the observations in time order");
    }
  }
  if (options.smoothing.enabled && options.method != SolveMethod::kReprojection)
    throw std::invalid_argument(
        "SolveMotion: the smoothing pass refines reprojection errors; the triangulate-then-fit "
        "baseline has none");
  const hanim::Skeleton& skeleton = solver.body().skeleton();
  const int n = skeleton.num_joints();
  MotionSolution out;
  out.motion.loa = skeleton.loa();
  out.motion.table = skeleton.table();
  out.motion.fps = fps;
  out.frames.resize(instants.size());
  std::vector<hanim::Pose> poses(instants.size(), hanim::Pose::Identity(n));
  MotionTracker tracker(solver, options);
  for (size_t i = 0; i < instants.size(); ++i) {
    out.frames[i] = tracker.Step(instants[i], &poses[i]);
    if (options.progress) options.progress(static_cast<int>(i) + 1, static_cast<int>(instants.size()));
  }
  out.summary = tracker.summary();
  out.instants = instants;
  for (size_t i = 0; i < instants.size(); ++i) {
    const std::vector<TagSighting>& more = out.frames[i].predicted;
    if (more.empty()) continue;
    out.instants[i].sightings.insert(out.instants[i].sightings.end(), more.begin(), more.end());
    SortSightings(&out.instants[i].sightings);
  }

  // Bridging: between two solved instants the poses are interpolated in time, before the first and
  // after the last the nearest is held; with no solved frame at all, the default pose stands.
  int prev = -1;
  for (size_t i = 0; i < instants.size(); ++i) {
    if (out.frames[i].status != FrameStatus::kBridged) {
      prev = static_cast<int>(i);
      continue;
    }
    int next = -1;
    for (size_t k = i + 1; k < instants.size() && next < 0; ++k)
      if (out.frames[k].status != FrameStatus::kBridged) next = static_cast<int>(k);
    SolvedFrame& f = out.frames[i];
    const int64_t t = instants[i].t_ns;
    if (prev >= 0 && next >= 0) {
      const double w =
          static_cast<double>(t - instants[prev].t_ns) / static_cast<double>(instants[next].t_ns - instants[prev].t_ns);
      poses[i] = Interpolate(poses[prev], poses[next], w);
    } else if (prev >= 0 || next >= 0) {
      poses[i] = poses[prev >= 0 ? prev : next];
    }
    double confidence = 0;
    for (int k : {prev, next}) {
      if (k < 0) continue;
      confidence = std::max(confidence, BridgedConfidence(out.frames[k].confidence, t - instants[k].t_ns));
    }
    f.confidence = confidence;
  }

  if (options.smoothing.enabled) {
    const double s0 = util::ThreadCpuSeconds();
    SmoothMotion(solver, out.instants, options.smoothing, &poses);
    out.summary.smoothing_seconds = util::ThreadCpuSeconds() - s0;
  }

  for (size_t i = 0; i < instants.size(); ++i) hanim::AddFrame(&out.motion, out.frames[i].t_ns, std::move(poses[i]));
  return out;
}

}  // namespace hanimcap::solve
