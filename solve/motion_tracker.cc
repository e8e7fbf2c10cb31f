#include "solve/motion_tracker.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "solve/pose_init.h"
#include "solve/triangulate.h"
#include "util/cpu_time.h"

namespace hanimcap::solve {
namespace {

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
hanim::Pose Predict(const hanim::Pose& p0, int64_t t0, const std::vector<bool>& seen0, const hanim::Pose& p1,
                    int64_t t1, const std::vector<bool>& seen1, int64_t t) {
  const double ratio = static_cast<double>(t - t1) / static_cast<double>(t1 - t0);
  hanim::Pose out = p1;
  out.root_translation = p1.root_translation + ratio * (p1.root_translation - p0.root_translation);
  for (size_t j = 0; j < p1.rotations.size(); ++j) {
    if (seen0[j] && seen1[j]) out.rotations[j] = Extrapolate(p0.rotations[j], p1.rotations[j], ratio);
  }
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

bool LostTrack(const PoseSolveStats& s, double lost_rms_px) {
  return s.rms_px > lost_rms_px || 2 * s.outliers > s.corners;
}

// The better of two solves of one frame: fewer outliers, then the lower RMS.
bool Better(const PoseSolveStats& a, const PoseSolveStats& b) {
  return a.outliers != b.outliers ? a.outliers < b.outliers : a.rms_px < b.rms_px;
}

// The prediction needs two solved frames close in time; after a longer gap the subject may have
// done anything, and the frame is initialised from its own tags instead.
constexpr int64_t kMaxGapNs = 250'000'000;

}  // namespace

double BridgedConfidence(double solved_confidence, int64_t gap_ns) {
  constexpr double kBridgeHalfLifeNs = 0.1e9;
  return solved_confidence * std::exp2(-std::abs(static_cast<double>(gap_ns)) / kBridgeHalfLifeNs);
}

MotionTracker::MotionTracker(const PoseSolver& solver, const MotionSolveOptions& options)
    : solver_(solver),
      options_(options),
      misses_(solver.rig().cameras.size() * solver.tags().size(), 0),
      retry_frame_(misses_.size(), 0) {
  options_.Check();
  options_.progress = nullptr;
}

void MotionTracker::Count(const SolvedFrame& f) {
  ++summary_.frames;
  summary_.solved += f.status == FrameStatus::kSolved;
  summary_.initialised += f.status == FrameStatus::kInitialised;
  summary_.bridged += f.status == FrameStatus::kBridged;
  summary_.rms_px = corners_ > 0 ? std::sqrt(sum_sq_px_ / corners_) : 0;
  const int solved = summary_.solved + summary_.initialised;
  summary_.ms_per_frame = solved > 0 ? 1e3 * summary_.solve_seconds / solved : 0;
}

SolvedFrame MotionTracker::Step(const InstantObservations& instant, hanim::Pose* pose) {
  if (previous_t_ns_ && instant.t_ns <= *previous_t_ns_)
    throw std::invalid_argument("MotionTracker: frame " + std::to_string(instant.instant) + " (t " +
                                std::to_string(instant.t_ns) + " ns) is not later than the frame before it (t " +
                                std::to_string(*previous_t_ns_) + " ns); step the frames in time order");
  if (!first_t_ns_) first_t_ns_ = instant.t_ns;
  previous_t_ns_ = instant.t_ns;
  SolvedFrame f;
  f.frame = instant.instant;
  f.t_ns = instant.t_ns - *first_t_ns_;
  if (static_cast<int>(instant.sightings.size()) < options_.min_sightings) return Bridge(instant, f, pose);

  const double cpu0 = util::ThreadCpuSeconds();
  const bool tracking = last_ && instant.t_ns - last_->t_ns <= kMaxGapNs;
  hanim::Pose prediction;
  if (tracking) prediction = Prediction(instant.t_ns);
  hanim::Pose solved;
  if (options_.method == SolveMethod::kTriangulateThenFit) {
    if (!FitPoints(instant, tracking, prediction, &f, &solved)) return Bridge(instant, f, pose);
    summary_.solve_seconds += util::ThreadCpuSeconds() - cpu0;
    Keep(instant, solver_.MovedJoints(instant), std::move(solved), &f, pose);
    Count(f);
    return f;
  }
  SolveCorners(instant, tracking, prediction, &f, &solved);
  summary_.solve_seconds += util::ThreadCpuSeconds() - cpu0;
  const InstantObservations used =
      AddPredictedSightings(instant, f.status == FrameStatus::kSolved ? &prediction : nullptr, &f, &solved);
  Keep(instant, solver_.MovedJoints(used), std::move(solved), &f, pose);
  Count(f);
  return f;
}

SolvedFrame MotionTracker::Bridge(const InstantObservations& instant, SolvedFrame f, hanim::Pose* pose) {
  *pose = last_ ? last_->pose : hanim::Pose::Identity(solver_.body().skeleton().num_joints());
  f.confidence = last_ ? BridgedConfidence(last_->confidence, instant.t_ns - last_->t_ns) : 0;
  Count(f);
  return f;
}

hanim::Pose MotionTracker::Prediction(int64_t t_ns) const {
  return before_last_ && last_->t_ns - before_last_->t_ns <= kMaxGapNs
             ? Predict(before_last_->pose, before_last_->t_ns, before_last_->seen, last_->pose, last_->t_ns,
                       last_->seen, t_ns)
             : last_->pose;
}

hanim::Pose MotionTracker::StartFromTags(const InstantObservations& instant) const {
  const InitialPose init = EstimateInitialPose(solver_.body(), solver_.tags(), solver_.rig(), instant, options_.init);
  // Without a usable initial pose, start from the last solved one (or the default pose).
  return init.ok || !last_ ? init.pose : last_->pose;
}

bool MotionTracker::FitPoints(const InstantObservations& instant, bool tracking, const hanim::Pose& prediction,
                              SolvedFrame* f, hanim::Pose* solved) const {
  const std::vector<TagPoint> points = TriangulateTagCenters(solver_.rig(), instant, options_.triangulation);
  if (static_cast<int>(points.size()) < options_.min_sightings) return false;
  FitStats fit = FitSkeletonToPoints(solver_.body(), solver_.tags(), points,
                                     tracking ? prediction : StartFromTags(instant), solved, options_.fit);
  f->status = tracking ? FrameStatus::kSolved : FrameStatus::kInitialised;
  if (tracking && fit.rms_mm > options_.lost_rms_mm) {  // lost, as the corner solver's case in SolveCorners
    hanim::Pose again;
    const FitStats s =
        FitSkeletonToPoints(solver_.body(), solver_.tags(), points, StartFromTags(instant), &again, options_.fit);
    if (s.rms_mm < fit.rms_mm) {
      fit = s;
      *solved = std::move(again);
      f->status = FrameStatus::kInitialised;
    }
  }
  f->stats.sightings = fit.points;
  f->stats.iterations = fit.iterations;
  f->stats.converged = fit.converged;
  f->stats.cameras = static_cast<int>(solver_.rig().cameras.size());
  f->rms_mm = fit.rms_mm;
  return true;
}

void MotionTracker::SolveCorners(const InstantObservations& instant, bool tracking, const hanim::Pose& prediction,
                                 SolvedFrame* f, hanim::Pose* solved) const {
  if (!tracking) {
    f->stats = solver_.Solve(instant, StartFromTags(instant), nullptr, solved);
    f->status = FrameStatus::kInitialised;
    return;
  }
  f->stats = solver_.Solve(instant, prediction, &prediction, solved);
  f->status = FrameStatus::kSolved;
  if (LostTrack(f->stats, options_.lost_rms_px)) {
    hanim::Pose again;
    const PoseSolveStats s = solver_.Solve(instant, StartFromTags(instant), nullptr, &again);
    if (Better(s, f->stats)) {
      f->stats = s;
      *solved = std::move(again);
      f->status = FrameStatus::kInitialised;
    }
  }
}

InstantObservations MotionTracker::AddPredictedSightings(const InstantObservations& instant, const hanim::Pose* prior,
                                                         SolvedFrame* f, hanim::Pose* solved) {
  const SightingPredictionOptions& o = options_.prediction;
  if (!options_.find_predicted || !o.enabled) return instant;
  const double cpu0 = util::ThreadCpuSeconds();
  InstantObservations current = instant;
  const auto with = [&](const std::vector<TagSighting>& more) {
    InstantObservations out = current;
    out.sightings.insert(out.sightings.end(), more.begin(), more.end());
    SortSightings(&out.sightings);
    return out;
  };
  for (int round = 0; round < o.rounds; ++round) {
    const std::vector<PredictedSighting> predicted = NotBackingOff(PredictSightings(
        solver_.body(), solver_.tags(), solver_.rig(), current, *solved, last_ ? &last_->pose : nullptr, o));
    summary_.predictions += static_cast<int>(predicted.size());
    if (predicted.empty()) break;
    std::vector<TagSighting> found;
    for (const TagSighting& s : options_.find_predicted(current, predicted)) {
      const auto p =
          std::lower_bound(predicted.begin(), predicted.end(), s, [](const PredictedSighting& a, const TagSighting& b) {
            return std::pair(a.rig_camera, a.tag) < std::pair(b.rig_camera, b.tag);
          });
      const bool as_predicted = p != predicted.end() && p->rig_camera == s.rig_camera && p->tag == s.tag &&
                                PredictionDistanceSigmas(*p, s) <= o.max_moved_sigmas;
      if (as_predicted)
        found.push_back(s);
      else
        ++f->predicted_dropped;
    }
    if (found.empty()) {
      CountMisses(predicted, {});
      break;
    }
    InstantObservations next = with(found);
    hanim::Pose pose;
    PoseSolveStats stats = solver_.Solve(next, *solved, prior, &pose);
    // Identity comes from the body model: a sighting the pose solved with it cannot explain is
    // not the tag it was taken for (or the model is wrong there), and goes.
    std::vector<TagSighting> kept;
    for (const TagSighting& s : found) {
      if (SightingResidualChi2(solver_.body(), solver_.tags(), solver_.rig(), pose, s, o.held_sigma_px) <=
          o.max_residual_chi2)
        kept.push_back(s);
    }
    f->predicted_dropped += static_cast<int>(found.size() - kept.size());
    CountMisses(predicted, kept);
    if (kept.empty()) break;
    if (kept.size() != found.size()) {
      next = with(kept);
      stats = solver_.Solve(next, *solved, prior, &pose);
    }
    f->stats = stats;
    *solved = std::move(pose);
    current = std::move(next);
    f->predicted.insert(f->predicted.end(), kept.begin(), kept.end());
  }
  summary_.predicted += static_cast<int>(f->predicted.size());
  summary_.predicted_dropped += f->predicted_dropped;
  summary_.predict_seconds += util::ThreadCpuSeconds() - cpu0;
  return current;
}

std::vector<PredictedSighting> MotionTracker::NotBackingOff(std::vector<PredictedSighting> predicted) {
  const size_t tags = solver_.tags().size();
  const int frame = summary_.frames;  // this frame's index: it is counted after its step
  const auto waiting = [&](const PredictedSighting& p) { return retry_frame_[p.rig_camera * tags + p.tag] > frame; };
  const auto end = std::remove_if(predicted.begin(), predicted.end(), waiting);
  summary_.predictions_skipped += static_cast<int>(predicted.end() - end);
  predicted.erase(end, predicted.end());
  return predicted;
}

void MotionTracker::CountMisses(const std::vector<PredictedSighting>& searched, const std::vector<TagSighting>& kept) {
  const size_t tags = solver_.tags().size();
  const int frame = summary_.frames;
  for (const PredictedSighting& p : searched) {
    const size_t key = p.rig_camera * tags + p.tag;
    const bool hit = std::any_of(kept.begin(), kept.end(),
                                 [&](const TagSighting& s) { return s.rig_camera == p.rig_camera && s.tag == p.tag; });
    misses_[key] = hit ? 0 : std::min(misses_[key] + 1, 16);
    const int wait = misses_[key] > 0 ? (1 << (misses_[key] - 1)) - 1 : 0;
    retry_frame_[key] = frame + 1 + std::min(wait, options_.prediction.max_skipped_frames);
  }
}

void MotionTracker::Keep(const InstantObservations& instant, std::vector<bool> seen, hanim::Pose solved, SolvedFrame* f,
                         hanim::Pose* pose) {
  f->confidence = SolvedConfidence(f->stats);
  sum_sq_px_ += f->stats.rms_px * f->stats.rms_px * f->stats.corners;
  corners_ += f->stats.corners;
  *pose = solved;
  before_last_ = std::move(last_);
  last_ = Solved{std::move(solved), instant.t_ns, std::move(seen), f->confidence};
}

}  // namespace hanimcap::solve
