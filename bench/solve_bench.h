// hanimcap bench solve: the whole capture pipeline against a rendered session's truth. A subject
// drawn with real people's spread (segment scales, tags stuck a little off) performs a range of
// motion, a walk and squats in front of the rig; the rig is calibrated from its own rendered board
// session, the subject from the range of motion, and the session solved with several subsets of the
// cameras, by our pose solver and by the triangulate-then-fit baseline side by side.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bench/detection_bench.h"
#include "pipeline/board_session.h"
#include "pipeline/observer.h"
#include "pipeline/session_solve.h"
#include "solve/metrics.h"
#include "solve/motion_solver.h"
#include "synth/subject_variation.h"

namespace hanimcap::bench {

struct SolveBenchOptions {
  std::string scenario = "studio4";
  std::string rig_file = "calib/rigs/studio4.yaml";  // the true rig
  std::string markers_file = "hanim/markers/default-loa1.yaml";
  std::string board_file = "calib/boards/a2.yaml";
  // The motion: a range of motion (the subject calibration's frames), a walk and squats, blended.
  double rom_seconds = 9;
  double walk_seconds = 5;
  double squat_seconds = 5;
  double fps = 60;
  uint64_t seed = 1;
  double noise = 2;  // DN
  int jpeg_quality = 90;
  // Segment scales within about +-10 % of the default body, tags within 1 cm and 10 deg of their
  // spots (each drawn Gaussian and clipped at 2.5 sigma).
  synth::SubjectVariationOptions subject = [] {
    synth::SubjectVariationOptions v;
    v.height_sigma = 0;
    v.segment_sigma = 0.04;
    v.asymmetry_sigma = 0.004;
    v.mount_position_sigma = 0.004;
    v.mount_tilt_sigma = 0.07;
    v.mount_rotation_sigma = 0.07;
    return v;
  }();
  // The rig's calibration session (as bench calib renders it); with true_rig the true rig is used
  // instead (to tell the solver's errors from the calibration's).
  pipeline::BoardSessionSettings calibration = [] {
    pipeline::BoardSessionSettings s;
    s.views_per_camera = 20;
    s.noise = 2;
    s.jpeg_quality = 90;
    s.held_only = true;
    return s;
  }();
  bool true_rig = false;
  bool true_subject = false;  // solve with the true subject instead of the calibrated one
  // Camera subsets solved (names); empty: all the rig's cameras, its first two, its first one.
  std::vector<std::vector<std::string>> camera_sets;
  bool baseline = true;  // also triangulate-then-fit, for sets of two cameras or more
  bool smooth = false;   // our solver's smoothing pass
  double quad_decimate = pipeline::SessionSolveOptions{}.quad_decimate;  // the detector's
  bool predicted_sightings = true;  // pipeline::SessionSolveOptions::predicted_sightings
  std::string work_dir = "out/bench/solve";
  bool reuse = false;           // keep the sessions rendered by an earlier run with the same options
  pipeline::Observer observer;  // progress, and a line per stage ("bench solve: ...")
};

struct SolveBenchResult {
  std::string method;  // "hanimcap" or "triangulate"
  std::vector<std::string> cameras;
  solve::MotionError error;
  solve::MotionSolveSummary summary;
  // Subject calibration against the true subject (hanimcap rows; the baseline uses the same subject).
  double subject_scale_err_max = 0;  // largest |estimated - true| scale over the segments with child joints
  double subject_mount_err_mm = 0;   // mean distance of the tags' centres at rest from the true ones
  double subject_seconds = 0;
  // hanimcap rows: every sighting the motion solve used (pipeline::SolvedSightings) scored against
  // the rendered truth of its frame as bench detect scores detections (by size and by source), and
  // what the searches at the predictions cost.
  DetectScore sightings;
  pipeline::PredictedSightingStats predicted;
};

struct SolveBenchPipeline {
  int images = 0;
  double duration_s = 0;           // of the recorded motion
  double detect_s = 0;             // wall: decoding and detection, all cameras (one thread per camera)
  double solve_s = 0;              // thread CPU of the all-camera solve, its predicted sightings included
  double predict_s = 0;            // of which the predicted sightings' (frames read back, searches, re-solves)
  double realtime_factor = 0;      // duration / (detect + solve): above 1 is faster than real time
  double rig_position_err_mm = 0;  // the calibrated rig against the truth (largest, in the floor's world)
  double rig_rotation_err_deg = 0;
};

struct SolveBenchReport {
  std::vector<SolveBenchResult> results;
  SolveBenchPipeline pipeline;
};

// Throws std::runtime_error when a session cannot be rendered or calibrated.
SolveBenchReport RunSolveBench(const SolveBenchOptions& options);

// JSON lines: per result {"bench":"solve","method":...,"scenario":...,"cameras":N,"frames":N,
// "mpjpe_mm":...,"joint_angle_rmse_deg":...,"ms_per_frame":...,"bridged":N,...; hanimcap rows also
// "sightings":{"recall_whole":...,"wrong_ids":N,"by_size":[...],"by_source":{...}} and
// "predicted":{"searched":N,"found":N,"kept":N,"skipped":N,"dropped":N,"ms_per_search":...,
// "failed":{"outside":N,...},...}}; then one
// {"bench":"solve","pipeline":true,...}.
std::vector<std::string> SolveBenchJson(const SolveBenchOptions& options, const SolveBenchReport& report);
// The results, then per hanimcap row its sightings by size (as bench detect's table).
std::string SolveBenchTable(const SolveBenchReport& report);

}  // namespace hanimcap::bench
