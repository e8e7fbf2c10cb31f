// Solving while capturing (`hanimcap live`): the capture threads hand every frame to Push, which
// never blocks; a detection thread decodes and searches the frames (one TagTracker per camera, in
// time order across cameras), and a solve thread puts each camera's clock onto the host's (the
// running median of host - device, capture/clock_alignment.h), groups the frames into instants by
// GroupObservations' rules as soon as no later frame can change an instant, and steps a
// solve::MotionTracker. The recording keeps every frame; solving skips the oldest waiting frames
// when detection falls behind, and counts them.
#pragma once

#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "calib/rig.h"
#include "capture/frame.h"
#include "capture/frame_source.h"
#include "capture/tag_observation.h"
#include "capture/tag_search.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/pose.h"
#include "hanim/subject.h"
#include "solve/motion_solver.h"

namespace hanimcap::pipeline {

struct LiveSolveOptions {
  // The tag detector's quad decimation: 1, as SessionSolveOptions::quad_decimate explains.
  double quad_decimate = 1;
  // Frames of one camera waiting for detection; a frame pushed beyond it pushes out the oldest
  // (skipped). 4 frames hold 130 ms at 30 fps: more only adds latency when detection is too slow.
  int queue_depth = 4;
  // Frames of different cameras within this of an instant belong to it; 0: half a frame at the
  // highest camera rate, as `hanimcap solve` groups.
  int64_t sync_tolerance_ns = 0;
  // An instant still lacking a camera's frame is solved without it this long (wall time) after its
  // first frame was detected: a stalled camera delays the solve by no more.
  double max_wait_s = 0.25;
  // The per-frame solve (smoothing is not used: a live solve is causal).
  solve::MotionSolveOptions motion;
  // Model-predicted sightings, searched in the frames of each instant as it is solved
  // (SessionSolveOptions::predicted_sightings); `search`'s family is set from the marker set.
  bool predicted_sightings = true;
  capture::TagSearchOptions search;

  // Throws std::invalid_argument naming the field for a quad_decimate below 1, a negative
  // max_wait_s, or what search.Check() refuses.
  void Check() const;
};

struct LiveStats {
  int pushed = 0;
  int skipped = 0;   // pushed out of a full queue before detection (never detected nor solved)
  int detected = 0;  // frames decoded (or found undecodable) and searched
  int undecodable = 0;
  int late = 0;           // detected after their instant had been solved: not used
  int instants = 0;       // instants stepped
  int solved = 0;         // of those, solved or initialised (the others bridged)
  double latency_ms = 0;  // mean, from the Push of an instant's first frame to its solve
  double max_latency_ms = 0;
  double detect_ms_per_frame = 0;  // CPU of the detection thread
  double solve_ms_per_frame = 0;   // CPU per solved instant (MotionTracker's summary)
  double rms_px = 0;               // over the corners of every solved instant
  int predicted_searched = 0;      // predicted sightings searched for, and found and kept
  int predicted_kept = 0;
  double predict_ms_per_frame = 0;  // CPU per solved instant of the predictions, searches and re-solves
};

// What a preview shows of one camera: its latest frame that went into a stepped instant (for a
// camera outside the rig, its latest frame detected), the tags detected in it, and the pose solved
// at that instant.
struct LivePreviewFrame {
  cv::Mat gray;  // empty before the first frame, or when it did not decode
  std::vector<capture::TagObservation> tags;
  uint64_t seq = 0;
  int instant = -1;  // -1: none (a camera outside the rig, or nothing solved yet)
  solve::SolvedFrame solved;
  hanim::Pose pose;
};

class LiveSolver {
 public:
  // `cameras`: the capture's cameras, indexed as Push's `camera` (name, size, pixel format, rate);
  // the rig's cameras among them are solved with, the others only previewed. `subject` wears its
  // marker set (subject.markers, one tag family). Throws std::runtime_error when no camera is in the
  // rig or the marker set mixes families. Starts the threads.
  LiveSolver(const calib::Rig& rig, const hanim::Subject& subject, std::vector<capture::CameraInfo> cameras,
             const LiveSolveOptions& options = {});
  ~LiveSolver();  // stops the threads, as Finish does, dropping the result
  LiveSolver(const LiveSolver&) = delete;
  LiveSolver& operator=(const LiveSolver&) = delete;

  // A frame of camera `camera` (frame.data as the camera's pixel format says; t_ns and host_t_ns
  // stamped). Copies it and returns at once, from any thread. Frames of one camera come in order.
  // Throws std::out_of_range for a camera index outside `cameras`, std::logic_error after Finish.
  void Push(int camera, const capture::Frame& frame);

  LiveStats stats() const;

  // Per camera (`cameras`' order) what a preview shows of it (report/live_preview.h draws it).
  std::vector<LivePreviewFrame> LatestFrames() const;
  // What the solve sees: the capture's cameras, the rig's among them, the body and its tags.
  const std::vector<capture::CameraInfo>& cameras() const;
  const calib::Rig& rig() const;
  int RigIndex(int camera) const;  // the camera's index in rig(), -1 when it is not in it
  const hanim::Body& body() const;
  const std::vector<hanim::PlacedTag>& tags() const;

  // Detects and solves every frame still waiting, stops the threads and returns the motion (the
  // causal pass: a bridged instant holds the last solved pose), one SolvedFrame per instant and the
  // summary, t_ns from the first instant. Rethrows what failed in a thread. Once only
  // (std::logic_error after).
  solve::MotionSolution Finish();

  // The state the threads share (live_solve.cc).
  struct State;

 private:
  std::unique_ptr<State> state_;
  std::thread detect_thread_, solve_thread_;
};

}  // namespace hanimcap::pipeline
