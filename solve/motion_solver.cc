#include "solve/motion_solver.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "solve/motion_smoothing.h"

namespace solve {
namespace {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// q1 carried on by the change from q0 to q1, `ratio` times over (ratio 1: the same change again).
Eigen::Quaterniond Extrapolate(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double ratio) {
  Eigen::AngleAxisd step(q0.conjugate() * q1);
  step.angle() *= ratio;
  return (q1 * Eigen::Quaterniond(step)).normalized();
}

// The pose at time t from the last two solved ones (at t0 < t1), at constant velocity for the root
// and for every joint that both frames saw (`seen0`, `seen1`); a joint either did not see is held
// where the last frame left it: its velocity is unknown, and carrying a guess on frame after frame
// would swing an unseen foot round and round.
hanim::Pose Predict(const hanim::Pose& p0, int64_t t0, const std::vector<bool>& seen0, const hanim::Pose& p1, int64_t t1,
                    const std::vector<bool>& seen1, int64_t t) {
  const double ratio = static_cast<double>(t - t1) / static_cast<double>(t1 - t0);
  hanim::Pose out = p1;
  out.root_translation = p1.root_translation + ratio * (p1.root_translation - p0.root_translation);
  for (size_t j = 0; j < p1.rotations.size(); ++j) {
    if (seen0[j] && seen1[j]) out.rotations[j] = Extrapolate(p0.rotations[j], p1.rotations[j], ratio);
  }
  return out;
}

hanim::Pose Interpolate(const hanim::Pose& a, const hanim::Pose& b, double f) {
  hanim::Pose out = a;
  out.root_translation = (1 - f) * a.root_translation + f * b.root_translation;
  for (size_t j = 0; j < a.rotations.size(); ++j) out.rotations[j] = a.rotations[j].slerp(f, b.rotations[j]).normalized();
  return out;
}

// How far a solved frame's pose can be trusted, from what fixed it: tags seen by two cameras or more
// fix every seen segment in 3-D; one camera leaves each tag's distance to the depth its size gives.
double SolvedConfidence(const PoseSolveStats& s) {
  const double tags = std::min(1.0, s.sightings / 12.0);
  const double cameras = s.cameras >= 2 ? 1.0 : 0.5;
  const double inliers = s.corners > 0 ? 1.0 - static_cast<double>(s.outliers) / s.corners : 1.0;
  return tags * cameras * inliers;
}

bool LostTrack(const PoseSolveStats& s, double lost_rms_px) { return s.rms_px > lost_rms_px || 2 * s.outliers > s.corners; }

// The better of two solves of one frame: fewer outliers, then the lower RMS.
bool Better(const PoseSolveStats& a, const PoseSolveStats& b) {
  return a.outliers != b.outliers ? a.outliers < b.outliers : a.rms_px < b.rms_px;
}

// A bridged frame's confidence falls by half every kBridgeHalfLifeNs from its nearest solved frame.
constexpr double kBridgeHalfLifeNs = 0.1e9;

}  // namespace

const char* FrameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::kSolved: return "solved";
    case FrameStatus::kInitialised: return "initialised";
    case FrameStatus::kBridged: return "bridged";
  }
  return "?";
}

MotionSolution SolveMotion(const PoseSolver& solver, const std::vector<FrameObservations>& frames, double fps,
                           const MotionSolveOptions& options) {
  for (size_t i = 1; i < frames.size(); ++i) {
    if (frames[i].t_ns <= frames[i - 1].t_ns) {
      throw std::invalid_argument("SolveMotion: frame " + std::to_string(frames[i].frame) + " is not later than frame " +
                                  std::to_string(frames[i - 1].frame) + "; group the observations in time order");
    }
  }
  if (options.smoothing.enabled && options.method != SolveMethod::kReprojection)
    throw std::invalid_argument("SolveMotion: the smoothing pass refines reprojection errors; the triangulate-then-fit "
                                "baseline has none");
  const hanim::Skeleton& skeleton = solver.body().skeleton();
  const int n = skeleton.num_joints();
  MotionSolution out;
  out.motion.loa = skeleton.loa();
  out.motion.table = skeleton.table();
  out.motion.fps = fps;
  out.frames.resize(frames.size());
  std::vector<hanim::Pose> poses(frames.size(), hanim::Pose::Identity(n));
  std::vector<std::vector<bool>> seen(frames.size());  // per frame, the joints its tags moved
  // The prediction needs two solved frames close in time; after a longer gap the subject may have
  // done anything, and the frame is initialised from its own tags instead.
  const int64_t max_gap_ns = std::llround(0.25e9);
  int last = -1, before_last = -1;  // the last two solved frames
  double sum_sq_px = 0;
  int corners = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const FrameObservations& frame = frames[i];
    SolvedFrame& f = out.frames[i];
    f.frame = frame.frame;
    f.t_ns = frame.t_ns - frames.front().t_ns;
    if (static_cast<int>(frame.sightings.size()) < options.min_sightings) {
      if (options.progress) options.progress(static_cast<int>(i) + 1, static_cast<int>(frames.size()));
      continue;  // bridged below
    }
    const double cpu0 = ThreadCpuSeconds();
    seen[i] = solver.MovedJoints(frame);
    const bool tracking = last >= 0 && frame.t_ns - frames[last].t_ns <= max_gap_ns;
    hanim::Pose prediction;
    if (tracking) {
      prediction = before_last >= 0 && frames[last].t_ns - frames[before_last].t_ns <= max_gap_ns
                       ? Predict(poses[before_last], frames[before_last].t_ns, seen[before_last], poses[last],
                                 frames[last].t_ns, seen[last], frame.t_ns)
                       : poses[last];
    }
    auto initial_pose = [&] {
      const InitialPose init = EstimateInitialPose(solver.body(), solver.tags(), solver.rig(), frame, options.init);
      // Without a usable initial pose, start from the last solved one (or the default pose).
      return init.ok || last < 0 ? init.pose : poses[last];
    };
    if (options.method == SolveMethod::kTriangulateThenFit) {
      const std::vector<TagPoint> points = TriangulateTagCenters(solver.rig(), frame, options.triangulation);
      if (static_cast<int>(points.size()) < options.min_sightings) {
        if (options.progress) options.progress(static_cast<int>(i) + 1, static_cast<int>(frames.size()));
        continue;  // bridged
      }
      FitStats fit = FitSkeletonToPoints(solver.body(), solver.tags(), points, tracking ? prediction : initial_pose(),
                                         &poses[i], options.fit);
      f.status = tracking ? FrameStatus::kSolved : FrameStatus::kInitialised;
      if (tracking && fit.rms_mm > options.lost_rms_mm) {  // lost, as the corner solver's case below
        hanim::Pose again;
        const FitStats s = FitSkeletonToPoints(solver.body(), solver.tags(), points, initial_pose(), &again, options.fit);
        if (s.rms_mm < fit.rms_mm) {
          fit = s;
          poses[i] = std::move(again);
          f.status = FrameStatus::kInitialised;
        }
      }
      f.stats.sightings = fit.points;
      f.stats.iterations = fit.iterations;
      f.stats.converged = fit.converged;
      f.stats.cameras = static_cast<int>(solver.rig().cameras.size());
      f.rms_mm = fit.rms_mm;
    } else if (tracking) {
      f.stats = solver.Solve(frame, prediction, &prediction, &poses[i]);
      f.status = FrameStatus::kSolved;
      if (LostTrack(f.stats, options.lost_rms_px)) {
        hanim::Pose again;
        const PoseSolveStats s = solver.Solve(frame, initial_pose(), nullptr, &again);
        if (Better(s, f.stats)) {
          f.stats = s;
          poses[i] = std::move(again);
          f.status = FrameStatus::kInitialised;
        }
      }
    } else {
      f.stats = solver.Solve(frame, initial_pose(), nullptr, &poses[i]);
      f.status = FrameStatus::kInitialised;
    }
    out.summary.solve_seconds += ThreadCpuSeconds() - cpu0;
    f.confidence = SolvedConfidence(f.stats);
    sum_sq_px += f.stats.rms_px * f.stats.rms_px * f.stats.corners;
    corners += f.stats.corners;
    before_last = last;
    last = static_cast<int>(i);
    if (options.progress) options.progress(static_cast<int>(i) + 1, static_cast<int>(frames.size()));
  }

  // Bridging: between two solved frames the poses are interpolated in time, before the first and
  // after the last the nearest is held; with no solved frame at all, the default pose stands.
  int prev = -1;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (out.frames[i].status != FrameStatus::kBridged) {
      prev = static_cast<int>(i);
      continue;
    }
    int next = -1;
    for (size_t k = i + 1; k < frames.size() && next < 0; ++k)
      if (out.frames[k].status != FrameStatus::kBridged) next = static_cast<int>(k);
    SolvedFrame& f = out.frames[i];
    const int64_t t = frames[i].t_ns;
    if (prev >= 0 && next >= 0) {
      const double w =
          static_cast<double>(t - frames[prev].t_ns) / static_cast<double>(frames[next].t_ns - frames[prev].t_ns);
      poses[i] = Interpolate(poses[prev], poses[next], w);
    } else if (prev >= 0 || next >= 0) {
      poses[i] = poses[prev >= 0 ? prev : next];
    }
    double confidence = 0;
    for (int k : {prev, next}) {
      if (k < 0) continue;
      const double gap = std::abs(static_cast<double>(t - frames[k].t_ns));
      confidence = std::max(confidence, out.frames[k].confidence * std::exp2(-gap / kBridgeHalfLifeNs));
    }
    f.confidence = confidence;
  }

  if (options.smoothing.enabled) {
    const double s0 = ThreadCpuSeconds();
    SmoothMotion(solver, frames, options.smoothing, &poses);
    out.summary.smoothing_seconds = ThreadCpuSeconds() - s0;
  }

  for (size_t i = 0; i < frames.size(); ++i) {
    hanim::AddFrame(&out.motion, out.frames[i].t_ns, std::move(poses[i]));
    const FrameStatus s = out.frames[i].status;
    out.summary.solved += s == FrameStatus::kSolved;
    out.summary.initialised += s == FrameStatus::kInitialised;
    out.summary.bridged += s == FrameStatus::kBridged;
  }
  out.summary.frames = static_cast<int>(frames.size());
  out.summary.rms_px = corners > 0 ? std::sqrt(sum_sq_px / corners) : 0;
  const int solved = out.summary.solved + out.summary.initialised;
  out.summary.ms_per_frame = solved > 0 ? 1e3 * out.summary.solve_seconds / solved : 0;
  return out;
}

}  // namespace solve
