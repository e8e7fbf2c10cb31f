// A whole session's motion, frame by frame in time order: each frame warm-started from the previous
// one and held weakly to a constant-velocity prediction, initialised from its tags alone at the start
// and after the track was lost; frames with too few tags bridged from their neighbours with a
// stated confidence (never NaN); then, optionally, a smoothing pass over the whole sequence.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "hanim/motion.h"
#include "solve/instant_observations.h"
#include "solve/pose_init.h"
#include "solve/pose_solver.h"
#include "solve/sighting_prediction.h"
#include "solve/triangulate.h"

namespace hanimcap::solve {

enum class FrameStatus {
  kSolved,       // solved from the previous frame
  kInitialised,  // solved from its own tags' initial pose (first frame, or the track was lost)
  kBridged,      // too few tags: interpolated between the nearest solved frames (or held at the end)
};
const char* FrameStatusName(FrameStatus status);  // "solved", "initialised", "bridged"

struct SmoothingOptions {
  bool enabled = false;  // SolveMethod::kReprojection only
  // The smoothing pass: per joint and for the root, a penalty on the second difference of the
  // rotations (as rotation vectors) and of the translation over time, at these sigmas per frame^2,
  // against each frame's tags. Sized on a walk: a knee swinging 0.5 rad at 1 Hz accelerates by
  // 0.5 (2 pi)^2 = 20 rad/s^2, 0.0055 rad per frame^2 at 60 fps (0.022 at 30 fps); the pelvis by
  // about 2 m/s^2, 0.0006 m per frame^2. Such motion costs under a sigma, noise several.
  double rotation_accel_sigma_rad = 0.02;
  double translation_accel_sigma_m = 0.003;
  int window = 60;  // frames per sliding window (overlapping by half)

  // Throws std::invalid_argument naming the field for a window below 3 or a sigma that is not
  // positive (whether or not enabled).
  void Check() const;
};

enum class SolveMethod {
  kReprojection,  // the pose solver: every tag corner's reprojection error (PoseSolver)
  // The baseline, for comparison only: each frame's tag centres triangulated, then the skeleton
  // fitted to the points (solve/triangulate.h); tracking, bridging and smoothing as above.
  kTriangulateThenFit,
};

// What a search of an instant's images finds of the sightings the pose predicts (the caller has
// the images; pipeline/predicted_sightings.h searches a session's): the sightings found, their
// corners and covariances from the search, `predicted` saying how.
using PredictedSightingFinder =
    std::function<std::vector<TagSighting>(const InstantObservations&, const std::vector<PredictedSighting>&)>;

struct MotionSolveOptions {
  SolveMethod method = SolveMethod::kReprojection;
  PoseSolverOptions solver;
  InitOptions init;
  TriangulationOptions triangulation;  // kTriangulateThenFit
  FitOptions fit;                      // kTriangulateThenFit
  SmoothingOptions smoothing;
  // A frame with fewer sightings (kTriangulateThenFit: triangulated tags) is bridged, not solved:
  // too few tags fix no skeleton.
  int min_sightings = 3;
  // A solved frame whose reprojection RMS exceeds this, or with over half its corners outliers, has
  // lost track: it is solved again from its own initial pose and the better of the two kept.
  double lost_rms_px = 3.0;
  // kTriangulateThenFit's test: the fitted tag centres this far from the triangulated ones (RMS).
  double lost_rms_mm = 20.0;
  // Model-predicted sightings (kReprojection only): after a frame is solved from its detections, the
  // tags it lacks are predicted in every camera and looked for by `find_predicted`, and the frame is
  // solved again with what is found (prediction.rounds times), each found sighting that disagrees
  // with the new pose dropped again. Off when find_predicted is empty or prediction.enabled false.
  SightingPredictionOptions prediction;
  PredictedSightingFinder find_predicted;
  // Called after every frame with the frames done and the total.
  std::function<void(int done, int total)> progress;

  // Throws std::invalid_argument naming the field for a lost_rms_px or lost_rms_mm that is not
  // positive, and for what the nested options' Check() refuse (solver, init, triangulation, fit,
  // smoothing, prediction).
  void Check() const;
};

struct SolvedFrame {
  int frame = 0;
  int64_t t_ns = 0;
  FrameStatus status = FrameStatus::kBridged;
  // 1 for a frame solved from enough tags in several cameras; lower with fewer cameras and tags;
  // for a bridged frame it falls with the distance (in time) to the nearest solved frame.
  double confidence = 0;
  // Zero for a bridged frame. kTriangulateThenFit: sightings = the tags triangulated, rms_px = 0, the
  // fit's residual in rms_mm.
  PoseSolveStats stats;
  double rms_mm = 0;
  // Sightings found at the pose's prediction and kept (they count in stats), and those found but
  // refused (not where predicted, SightingPredictionOptions::max_moved_sigmas) or dropped again
  // because the pose solved with them disagreed.
  std::vector<TagSighting> predicted;
  int predicted_dropped = 0;
};

struct MotionSolveSummary {
  int frames = 0;
  int solved = 0;
  int initialised = 0;
  int bridged = 0;
  double rms_px = 0;         // over the corners of every solved frame
  double solve_seconds = 0;  // thread CPU time of the per-frame solves
  double ms_per_frame = 0;   // solve_seconds over the solved frames
  double smoothing_seconds = 0;
  int predicted = 0;            // sightings found at predictions and kept
  int predicted_dropped = 0;    // found, then refused or dropped by the re-solve
  int predictions = 0;          // sightings predicted and searched for
  int predictions_skipped = 0;  // predicted but not searched for: missed in the frames before
  double predict_seconds = 0;   // thread CPU time of the predictions, searches and re-solves
};

struct MotionSolution {
  hanim::Motion motion;             // t_ns from 0 at the first frame
  std::vector<SolvedFrame> frames;  // one per motion frame
  // The instants as solved: the input's with each frame's predicted sightings added.
  std::vector<InstantObservations> instants;
  MotionSolveSummary summary;
};

// Solves every frame of `frames` (GroupObservations', in time order) with `solver`'s body, tags and
// rig (and its options, for kTriangulateThenFit too: the body, tags and rig are the same): the
// forward pass is solve::MotionTracker's (solve/motion_tracker.h), then the gaps are interpolated
// and the sequence smoothed. The
// motion's LOA and table are the solver body's skeleton's; fps is the nominal rate.
// Throws std::invalid_argument for options that fail Check() and for frames out of time order.
MotionSolution SolveMotion(const PoseSolver& solver, const std::vector<InstantObservations>& instants, double fps,
                           const MotionSolveOptions& options = {});

}  // namespace hanimcap::solve
