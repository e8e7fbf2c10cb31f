// SolveMotion's forward pass one frame at a time, for solving while capturing: each frame is solved
// from the constant-velocity prediction of the last two solved ones (or initialised from its own
// tags at the start and after the track was lost), as soon as it is complete. What only hindsight
// gives stays with SolveMotion: a frame with too few tags is held at the last solved pose here, and
// interpolated towards the next solved one there.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "hanim/pose.h"
#include "solve/instant_observations.h"
#include "solve/motion_solver.h"
#include "solve/pose_solver.h"

namespace hanimcap::solve {

// A bridged frame's confidence, `gap_ns` (either way) from a solved frame of `solved_confidence`:
// halved every 0.1 s.
double BridgedConfidence(double solved_confidence, int64_t gap_ns);

class MotionTracker {
 public:
  // `solver` must outlive the tracker. options.smoothing and options.progress are not used (they
  // belong to the whole sequence). Throws std::invalid_argument for options that fail Check().
  MotionTracker(const PoseSolver& solver, const MotionSolveOptions& options = {});

  // Solves the next frame, which must be later than the previous one (std::invalid_argument
  // otherwise), and writes its pose to *pose. The frame's t_ns is counted from the first frame
  // stepped. A frame with too few sightings is kBridged: the last solved pose held (the default
  // pose before any), its confidence the last solved frame's halved every 0.1 s since.
  SolvedFrame Step(const InstantObservations& instant, hanim::Pose* pose);

  // The frames stepped so far, as SolveMotion sums them (smoothing_seconds stays 0).
  const MotionSolveSummary& summary() const { return summary_; }

 private:
  struct Solved {
    hanim::Pose pose;
    int64_t t_ns = 0;        // the frame's own (not counted from the first)
    std::vector<bool> seen;  // the joints its tags moved
    double confidence = 0;
  };

  void Count(const SolvedFrame& f);
  // Step's parts. Bridge: `f` held at the last solved pose (kBridged), counted.
  SolvedFrame Bridge(const InstantObservations& instant, SolvedFrame f, hanim::Pose* pose);
  // The pose at t_ns from the last two solved frames (constant velocity), or the last one's.
  hanim::Pose Prediction(int64_t t_ns) const;
  // The frame's initial pose from its own tags, or the last solved one where they give none.
  hanim::Pose StartFromTags(const InstantObservations& instant) const;
  // kTriangulateThenFit: the skeleton fitted to the frame's tag centres, again from StartFromTags
  // when the prediction's fit is lost; false (to bridge) with too few triangulated tags.
  bool FitPoints(const InstantObservations& instant, bool tracking, const hanim::Pose& prediction, SolvedFrame* f,
                 hanim::Pose* solved) const;
  // kReprojection: the pose solver from the prediction, or from StartFromTags when not tracking
  // or the track was lost (the better of both kept).
  void SolveCorners(const InstantObservations& instant, bool tracking, const hanim::Pose& prediction, SolvedFrame* f,
                    hanim::Pose* solved) const;
  // The sightings `solved` predicts that options.find_predicted finds, rounds times: each round's
  // found sightings added, the frame solved again (from *solved, with the prediction's prior when
  // `prior`), those the new pose disagrees with dropped. Returns the instant with the sightings kept.
  InstantObservations AddPredictedSightings(const InstantObservations& instant, const hanim::Pose* prior,
                                            SolvedFrame* f, hanim::Pose* solved);
  // The predictions whose (camera, tag) is not backing off after misses
  // (SightingPredictionOptions::max_skipped_frames), and the misses' count after a search.
  std::vector<PredictedSighting> NotBackingOff(std::vector<PredictedSighting> predicted);
  void CountMisses(const std::vector<PredictedSighting>& searched, const std::vector<TagSighting>& kept);
  // A solved frame's confidence and reprojection sums; its pose becomes the last solved one.
  void Keep(const InstantObservations& instant, std::vector<bool> seen, hanim::Pose solved, SolvedFrame* f,
            hanim::Pose* pose);

  const PoseSolver& solver_;
  MotionSolveOptions options_;
  std::optional<int64_t> first_t_ns_, previous_t_ns_;
  std::optional<Solved> last_, before_last_;  // the last two solved frames
  MotionSolveSummary summary_;
  double sum_sq_px_ = 0;
  int corners_ = 0;
  // Per (rig camera, tag): the searches missed in a row, and the frame (index) to search again.
  std::vector<int> misses_, retry_frame_;
};

}  // namespace hanimcap::solve
