// The whole solve of a recorded session, as `hanimcap solve` runs it and `hanimcap bench solve`
// measures it: the subject's tags detected in every frame, grouped across cameras into instants
// (each camera's clock moved onto the first one's), the subject calibrated from the session's first
// seconds when asked, then every frame solved in time order (solve/motion_solver.h).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calib/rig.h"
#include "capture/detect_pipeline.h"
#include "capture/tag_observation.h"
#include "hanim/subject.h"
#include "pipeline/observer.h"
#include "pipeline/predicted_sightings.h"
#include "solve/instant_observations.h"
#include "solve/motion_solver.h"
#include "solve/subject_calibration.h"

namespace hanimcap::pipeline {

struct SessionSolveOptions {
  // Files; empty: the session's own rig.yaml / markers.yaml, and for the subject the default body
  // wearing the marker set as specified.
  std::string rig_file;
  std::string markers_file;
  std::string subject_file;
  int loa = 1;
  // Calibrate the subject from the first `subject_seconds` of the session (every frame of a
  // shorter one) before solving; the result replaces the subject given.
  bool calibrate_subject = false;
  double subject_seconds = 10;
  // The poses subject calibration starts from are solved with the nominal subject, whose tags land
  // centimetres from where this person's are: several pixels, not the detector's tenth of one. At the
  // detector's sigma the robust loss would take every tag for an outlier (and the tracker every frame
  // for lost), so that first pass floors the corner sigma here.
  double uncalibrated_corner_sigma_px = 2.0;
  solve::SubjectCalibrationOptions subject_calibration;
  // False: stop after the subject calibration (SessionSolve::solution stays empty).
  bool solve_motion = true;
  solve::MotionSolveOptions motion;
  // The detector's quad search decimation (capture::TagDetectorOptions::quad_decimate; its default,
  // 1.5, suits boards). Body tags are small, and the full-resolution search finds many more of the
  // small ones for a little more detection time (docs/BENCHMARKS.md, "Pose solving").
  double quad_decimate = 1;
  // Sightings moved to their instant's time (solve::GroupingOptions::interpolate_to_instant).
  bool interpolate_to_instant = true;
  // Model-predicted sightings in the motion solve (solve::MotionSolveOptions::prediction): each tag a
  // frame's detections lack looked for where the solved pose puts it, with `search` (its family
  // set from the marker set). Not used while the nominal subject's poses are solved for subject
  // calibration (its tags land centimetres off); instead, once the subject is calibrated, its
  // first seconds are solved again with them and the subject calibrated again, so that the tags
  // only the search finds get their mounts calibrated too. Off: the detections alone, for
  // comparison.
  bool predicted_sightings = true;
  capture::TagSearchOptions search;
  // Only these cameras (names) of the rig; empty: all.
  std::vector<std::string> cameras;
  Observer observer;  // progress, and a line per stage ("solve: ...")

  // Throws std::invalid_argument naming the field for an LOA other than 1 or 2, a subject_seconds or
  // uncalibrated_corner_sigma_px that is not positive, or a quad_decimate below 1.
  void Check() const;
};

struct SessionSolve {
  calib::Rig rig;          // the cameras used
  hanim::Subject subject;  // the subject solved with (calibrated, if asked)
  std::optional<solve::SubjectCalibration> subject_calibration;
  std::vector<std::string> camera_names;             // the session's cameras, its order
  std::vector<int64_t> clock_shift_ns;               // per session camera, added to its t_ns
  std::vector<capture::FrameDetections> detections;  // every frame of every camera, session order
  capture::DetectPipelineStats detect;
  std::vector<solve::InstantObservations> instants;  // the instants solved
  solve::GroupingStats grouping;
  solve::MotionSolution solution;
  PredictedSightingStats predicted;  // the searches of the motion solve
  double detect_seconds = 0;         // wall time of decoding and detection
  double seconds = 0;                // wall time of the whole solve
};

// The detection step alone, so that one detection can serve several solves (bench solve: 4, 2 and
// 1 cameras of one session): every frame of every camera searched for tags of `family`.
struct SessionDetections {
  std::vector<std::string> camera_names;
  double fps = 0;  // the highest of the cameras' nominal rates (30 when session.json gives none)
  std::vector<int64_t> clock_shift_ns;
  std::vector<capture::FrameDetections> detections;
  capture::DetectPipelineStats stats;
  double seconds = 0;
};
// `quad_decimate` as SessionSolveOptions'.
SessionDetections DetectSessionTags(const std::string& session, const std::string& family, double quad_decimate,
                                    const Observer& observer);

// The rig's cameras that the session recorded (`session_cameras`), and when `wanted` names some,
// only those. Throws std::runtime_error, naming `rig_file`, for a wanted camera the rig lacks or when
// no camera is left.
calib::Rig SelectCameras(const calib::Rig& rig, const std::string& rig_file,
                         const std::vector<std::string>& session_cameras, const std::vector<std::string>& wanted);
// The one tag family of `markers` (read from `file`); throws std::runtime_error for none or several.
std::string MarkerFamily(const hanim::MarkerSet& markers, const std::string& file);

// Throws std::invalid_argument naming the field for options that do not check, and
// std::runtime_error naming the file and what to do when the rig, marker set or subject cannot be
// read or do not fit the session (no camera of the rig in it, a camera asked for that the rig lacks,
// tags of several families).
SessionSolve SolveSession(const std::string& session, const SessionSolveOptions& options);
// The same from detections already made of `session` (its folder gives the default files).
SessionSolve SolveDetections(const std::string& session, const SessionDetections& detections,
                             const SessionSolveOptions& options);

// Every sighting the motion solve used, as detections (capture::FrameDetections, one per frame of
// each instant, in time order): the detected ones as moved to their instant's time, the predicted
// ones as found, each with its source (TagObservation::tracked and predicted). A frame that
// did not decode is there with decoded false.
std::vector<capture::FrameDetections> SolvedSightings(const SessionSolve& solve);
// SolvedSightings written to `path` in the tags.jsonl format (capture::DetectionsToJsonLine), so
// that anyone can score what the solve saw. Throws std::runtime_error naming the file when it
// cannot be written (an earlier file of that name is then left as it was).
void WriteSolvedSightings(const SessionSolve& solve, const std::string& path);

}  // namespace hanimcap::pipeline
