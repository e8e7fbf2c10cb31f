#include "pipeline/session_solve.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "capture/clock_alignment.h"
#include "capture/frame_sync.h"
#include "capture/session_reader.h"
#include "hanim/markers.h"
#include "solve/pose_solver.h"
#include "util/option_check.h"
#include "util/text_file.h"

namespace hanimcap::pipeline {
namespace {

namespace fs = std::filesystem;

void Stage(const Observer& observer, const std::string& line) { observer.Stage("solve: " + line); }

// A file given, or the session's own; the message says what to pass when neither exists.
std::string SessionFile(const std::string& given, const std::string& session, const std::string& name,
                        const std::string& flag) {
  if (!given.empty()) {
    if (!fs::is_regular_file(given)) throw std::runtime_error(given + " not found (given as " + flag + ")");
    return given;
  }
  const fs::path own = fs::path(session) / name;
  if (!fs::is_regular_file(own))
    throw std::runtime_error("the session " + session + " has no " + name + "; pass one with " + flag);
  return own.string();
}

// `session` given: with model-predicted sightings searched in its frames (their counts to *predicted).
solve::MotionSolution SolveFrames(const hanim::Subject& subject, const calib::Rig& rig,
                                  const std::vector<solve::InstantObservations>& instants, double fps,
                                  const SessionSolveOptions& options, const std::string& label,
                                  const std::string* session = nullptr, PredictedSightingStats* predicted = nullptr) {
  const hanim::Body body = hanim::MakeBody(subject);
  const solve::PoseSolver solver(body, hanim::PlaceTags(body, subject.markers), rig, options.motion.solver);
  solve::MotionSolveOptions motion = options.motion;
  motion.progress = [&](int done, int total) { options.observer.Progress(label, done, total); };
  std::optional<SessionSightingFinder> finder;
  if (session && options.predicted_sightings && motion.method == solve::SolveMethod::kReprojection) {
    capture::TagSearchOptions search = options.search;
    search.family = MarkerFamily(subject.markers, "the subject's marker set");
    finder.emplace(*session, subject.markers, search);
    motion.find_predicted = [&](const solve::InstantObservations& instant,
                                const std::vector<solve::PredictedSighting>& p) { return finder->Find(instant, p); };
  }
  solve::MotionSolution solution = solve::SolveMotion(solver, instants, fps, motion);
  if (finder && predicted) *predicted = finder->stats();
  options.observer.End(label);
  return solution;
}

// The subject to solve with: the one given (wearing the marker set given, if one is: the same
// person, retagged), or the default body wearing the marker set as specified; at the LOA asked, since
// its proportions carry over to any LOA (scales are per H-Anim 1.1 segment).
hanim::Subject ReadSubjectToSolve(const std::string& session, const SessionSolveOptions& options) {
  hanim::Subject subject;
  if (options.subject_file.empty()) {
    const std::string markers_file = SessionFile(options.markers_file, session, "markers.yaml", "--markers");
    subject.name = "nominal";
    subject.markers = hanim::ReadMarkerSet(markers_file);
  } else {
    subject = hanim::ReadSubject(options.subject_file);
    if (!options.markers_file.empty()) subject.markers = hanim::ReadMarkerSet(options.markers_file);
  }
  subject.loa = options.loa;
  return subject;
}

// out's detections grouped into instants across the rig's cameras, with out's clock shifts.
void GroupIntoInstants(double fps, const SessionSolveOptions& options, SessionSolve* out) {
  solve::GroupingOptions grouping;
  grouping.clock_shift_ns = out->clock_shift_ns;
  grouping.sync_tolerance_ns = capture::HalfFramePeriodNs(fps);
  grouping.interpolate_to_instant = options.interpolate_to_instant;
  out->grouping = {};
  out->instants = solve::GroupObservations(out->detections, out->camera_names, out->rig, out->subject.markers, grouping,
                                           &out->grouping);
}

// The subject calibrated from the instants of the first subject_seconds, which are solved first with
// the subject as given; it replaces out's subject. Returns whether it moved a camera's clock (time
// offsets estimated), after which the instants must be grouped again.
// out's subject calibration's subject becomes the one to solve with (at the LOA asked), said.
void UseCalibratedSubject(const SessionSolveOptions& options, SessionSolve* out) {
  const solve::SubjectCalibration& sc = *out->subject_calibration;
  out->subject = sc.subject;
  out->subject.loa = options.loa;
  Stage(options.observer, fmt::format("subject calibrated: reprojection RMS {:.3f} -> {:.3f} px over {} frames",
                                      sc.stats.rms_px_before, sc.stats.rms_px_after, sc.stats.frames));
}

std::vector<solve::InstantObservations> FirstSeconds(const SessionSolveOptions& options, const SessionSolve& out) {
  const int64_t end = out.instants.front().t_ns + std::llround(options.subject_seconds * 1e9);
  std::vector<solve::InstantObservations> first;
  for (const solve::InstantObservations& f : out.instants)
    if (f.t_ns <= end) first.push_back(f);
  return first;
}

bool CalibrateSubjectOnFirstSeconds(double fps, const SessionSolveOptions& options, SessionSolve* out) {
  const std::vector<solve::InstantObservations> first = FirstSeconds(options, *out);
  SessionSolveOptions uncalibrated = options;
  uncalibrated.motion.solver.min_corner_sigma_px =
      std::max(options.motion.solver.min_corner_sigma_px, options.uncalibrated_corner_sigma_px);
  uncalibrated.motion.smoothing.enabled = false;
  const solve::MotionSolution nominal = SolveFrames(out->subject, out->rig, first, fps, uncalibrated, "subject poses");
  Stage(options.observer, fmt::format("calibrating the subject on {} frames ({:.1f} s)", first.size(),
                                      1e-9 * static_cast<double>(first.back().t_ns - first.front().t_ns)));
  out->subject_calibration =
      solve::CalibrateSubject(out->subject, out->rig, first, nominal.motion.frames, options.subject_calibration);
  UseCalibratedSubject(options, out);
  const solve::SubjectCalibration& sc = *out->subject_calibration;
  bool shifted = false;
  for (size_t c = 0; c < sc.time_offset_s.size(); ++c) {
    if (sc.time_offset_s[c] == 0) continue;
    const auto it = std::find(out->camera_names.begin(), out->camera_names.end(), out->rig.cameras[c].camera.name);
    out->clock_shift_ns[it - out->camera_names.begin()] += std::llround(sc.time_offset_s[c] * 1e9);
    shifted = true;
  }
  return shifted;
}

// The tags only the search at the predictions finds (the small ones: shanks, feet) had no sighting
// in the first calibration, and kept their nominal mounts, centimetres and degrees off. The first
// seconds solved again with the calibrated subject and its predicted sightings, the subject is
// calibrated again from `nominal` (the priors stay the marker set's) with every sighting found.
void RecalibrateSubjectWithPredictedSightings(const std::string& session, double fps, const hanim::Subject& nominal,
                                              const SessionSolveOptions& options, SessionSolve* out) {
  const std::vector<solve::InstantObservations> first = FirstSeconds(options, *out);
  SessionSolveOptions calibrated = options;
  calibrated.motion.smoothing.enabled = false;
  const solve::MotionSolution poses =
      SolveFrames(out->subject, out->rig, first, fps, calibrated, "subject poses with predicted sightings", &session);
  Stage(options.observer,
        fmt::format("calibrating the subject again with {} predicted sightings", poses.summary.predicted));
  solve::SubjectCalibrationOptions again = options.subject_calibration;
  again.estimate_time_offsets = false;  // estimated by the first pass, and in the instants' times since
  solve::SubjectCalibration sc = solve::CalibrateSubject(nominal, out->rig, poses.instants, poses.motion.frames, again);
  sc.time_offset_s = out->subject_calibration->time_offset_s;
  sc.time_offset_sigma_s = out->subject_calibration->time_offset_sigma_s;
  out->subject_calibration = std::move(sc);
  UseCalibratedSubject(options, out);
}

}  // namespace

void SessionSolveOptions::Check() const {
  util::CheckOption(loa == 1 || loa == 2, "SessionSolveOptions::loa", loa, "hanimcap solves LOA 1 or 2");
  util::CheckOption(subject_seconds > 0, "SessionSolveOptions::subject_seconds", subject_seconds, "must be positive");
  util::CheckOption(uncalibrated_corner_sigma_px > 0, "SessionSolveOptions::uncalibrated_corner_sigma_px",
                    uncalibrated_corner_sigma_px, "must be positive");
  util::CheckOption(quad_decimate >= 1, "SessionSolveOptions::quad_decimate", quad_decimate, "must be at least 1");
  search.Check();
}

calib::Rig SelectCameras(const calib::Rig& rig, const std::string& rig_file,
                         const std::vector<std::string>& session_cameras, const std::vector<std::string>& wanted) {
  for (const std::string& name : wanted) {
    const bool in_rig = std::any_of(rig.cameras.begin(), rig.cameras.end(),
                                    [&](const calib::RigCamera& c) { return c.camera.name == name; });
    if (!in_rig) throw std::runtime_error("camera " + name + " is not in the rig " + rig_file);
  }
  calib::Rig out = rig;
  out.cameras.clear();
  for (const calib::RigCamera& c : rig.cameras) {
    const bool recorded =
        std::find(session_cameras.begin(), session_cameras.end(), c.camera.name) != session_cameras.end();
    const bool asked = wanted.empty() || std::find(wanted.begin(), wanted.end(), c.camera.name) != wanted.end();
    if (recorded && asked) out.cameras.push_back(c);
  }
  if (out.cameras.empty())
    throw std::runtime_error("no camera of the rig " + rig_file +
                             " is in the session (its cameras: " + fmt::format("{}", fmt::join(session_cameras, ", ")) +
                             "); calibrate this session's cameras or pass the rig that holds them");
  return out;
}

std::string MarkerFamily(const hanim::MarkerSet& markers, const std::string& file) {
  std::set<std::string> families;
  for (const hanim::TagMount& t : markers.tags) families.insert(t.family);
  if (families.empty()) throw std::runtime_error(file + " lists no tags");
  if (families.size() > 1)
    throw std::runtime_error(file + " mixes tag families (" + fmt::format("{}", fmt::join(families, ", ")) +
                             "); hanimcap detects one family per session: print the subject's tags from one family");
  return *families.begin();
}

SessionDetections DetectSessionTags(const std::string& session, const std::string& family, double quad_decimate,
                                    const Observer& observer) {
  const auto t0 = std::chrono::steady_clock::now();
  capture::SessionReaderOptions reader_options;
  reader_options.decode = false;  // the pipeline's workers decode, one per camera
  capture::SessionReader reader(session, reader_options);
  SessionDetections out;
  for (const capture::CameraInfo& c : reader.cameras()) {
    out.camera_names.push_back(c.name);
    out.fps = std::max(out.fps, c.fps);
  }
  if (!(out.fps > 0)) out.fps = 30;  // a session.json without rates: the common webcam rate
  capture::DetectPipelineOptions options;
  options.tracker.detector.family = family;
  options.tracker.detector.quad_decimate = quad_decimate;
  capture::ClockAlignment clocks(static_cast<int>(reader.cameras().size()));
  out.stats = capture::DetectSession(
      reader, options,
      [&](const capture::FrameDetections& d, const capture::Frame& frame) {
        clocks.Add(d.camera, frame);
        out.detections.push_back(d);
      },
      [&](int done, int total) { observer.Progress("detect", done, total); });
  observer.End("detect");
  out.clock_shift_ns = clocks.Shifts();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

SessionSolve SolveDetections(const std::string& session, const SessionDetections& detections,
                             const SessionSolveOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  options.Check();
  SessionSolve out;
  const std::string rig_file = SessionFile(options.rig_file, session, "rig.yaml", "--rig");
  out.rig = SelectCameras(calib::ReadRig(rig_file), rig_file, detections.camera_names, options.cameras);
  out.subject = ReadSubjectToSolve(session, options);
  out.camera_names = detections.camera_names;
  out.clock_shift_ns = detections.clock_shift_ns;
  out.detections = detections.detections;
  out.detect = detections.stats;
  out.detect_seconds = detections.seconds;
  GroupIntoInstants(detections.fps, options, &out);
  if (out.instants.empty())
    throw std::runtime_error("the session " + session + " has no frames from the rig's cameras");
  const hanim::Subject nominal = out.subject;
  if (options.calibrate_subject && CalibrateSubjectOnFirstSeconds(detections.fps, options, &out))
    GroupIntoInstants(detections.fps, options, &out);  // with the cameras' time offsets
  if (options.calibrate_subject && options.predicted_sightings)
    RecalibrateSubjectWithPredictedSightings(session, detections.fps, nominal, options, &out);
  if (options.solve_motion)
    out.solution =
        SolveFrames(out.subject, out.rig, out.instants, detections.fps, options, "solve", &session, &out.predicted);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() + detections.seconds;
  return out;
}

SessionSolve SolveSession(const std::string& session, const SessionSolveOptions& options) {
  options.Check();
  std::string family;
  if (options.subject_file.empty() || !options.markers_file.empty()) {
    const std::string markers_file = SessionFile(options.markers_file, session, "markers.yaml", "--markers");
    family = MarkerFamily(hanim::ReadMarkerSet(markers_file), markers_file);
  } else {
    family = MarkerFamily(hanim::ReadSubject(options.subject_file).markers, options.subject_file);
  }
  return SolveDetections(session, DetectSessionTags(session, family, options.quad_decimate, options.observer), options);
}

std::vector<capture::FrameDetections> SolvedSightings(const SessionSolve& solve) {
  std::vector<capture::FrameDetections> out;
  for (const solve::InstantObservations& instant : solve.solution.instants) {
    for (const solve::InstantFrame& frame : instant.frames) {
      if (frame.rig_camera < 0) continue;
      capture::FrameDetections d;
      d.camera = frame.camera;
      d.seq = frame.seq;
      d.t_ns = frame.t_ns;
      d.decoded = frame.decoded;
      for (const solve::TagSighting& s : instant.sightings) {
        if (s.rig_camera != frame.rig_camera) continue;
        const hanim::TagMount& mount = solve.subject.markers.tags.at(s.tag);
        capture::TagObservation t;
        t.camera = frame.camera;
        t.seq = frame.seq;
        t.t_ns = frame.t_ns;
        t.family = mount.family;
        t.id = mount.id;
        t.corners = s.corners;
        t.corner_cov = s.corner_cov;
        t.margin = s.margin;
        t.tracked = s.tracked;
        t.predicted = s.predicted;
        d.tags.push_back(t);
      }
      std::sort(d.tags.begin(), d.tags.end(),
                [](const capture::TagObservation& a, const capture::TagObservation& b) { return a.id < b.id; });
      out.push_back(std::move(d));
    }
  }
  return out;
}

void WriteSolvedSightings(const SessionSolve& solve, const std::string& path) {
  const std::vector<capture::FrameDetections> frames = SolvedSightings(solve);
  util::WriteFileAtomically(path, [&](std::ostream& file) {
    for (const capture::FrameDetections& d : frames)
      file << capture::DetectionsToJsonLine(d, solve.camera_names.at(d.camera)) << '\n';
  });
}

}  // namespace hanimcap::pipeline
