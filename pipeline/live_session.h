// Recording webcams and solving the motion while they record, as `hanimcap live` runs it: the
// recording of pipeline/record_session.h, every frame also pushed into a pipeline::LiveSolver, and
// when it ends the motion written beside the frames it came from (SESSION/live/motion.{json,bvh,x3d}
// and stats.json), with the rig and marker set copied into the session so that `hanimcap solve
// SESSION` can solve it again offline (with hindsight: bridging, smoothing, subject calibration).
#pragma once

#include <functional>
#include <string>

#include "pipeline/live_solve.h"
#include "pipeline/record_session.h"
#include "solve/motion_solver.h"

namespace hanimcap::pipeline {

struct LiveSessionOptions {
  RecordOptions record;  // the cameras and the session; its callbacks are the live session's own
  std::string rig_file;
  std::string markers_file;  // the marker set; may be left empty when the subject wears one
  std::string subject_file;  // empty: the default body wearing the marker set as specified
  LiveSolveOptions solve;
  // Called once the rig and the subject are read, before any camera is opened.
  std::function<void()> on_ready;
  // Called about ten times a second on the calling thread once the solver runs (the preview window,
  // which must be drawn from one thread).
  std::function<void(const LiveSolver& solver)> on_tick;
};

struct LiveSession {
  RecordResult recorded;
  solve::MotionSolution solution;  // the causal solve: a bridged instant holds the last solved pose
  LiveStats stats;
  std::string motion_dir;  // SESSION/live
};

// Reads the rig and the subject before any camera is opened (a bad file costs no recording), then
// records and solves until the recording ends. Throws OptionError when neither the marker set nor the
// subject gives tags, what RecordSession and LiveSolver throw, and std::runtime_error naming a motion
// file that cannot be written; a camera that fails is the recording's to report (recorded.ok()).
LiveSession RecordLiveSession(const LiveSessionOptions& options);

}  // namespace hanimcap::pipeline
