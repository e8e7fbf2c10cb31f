#include "pipeline/live_session.h"

#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/subject.h"
#include "pipeline/motion_files.h"
#include "pipeline/option_error.h"
#include "util/text_file.h"

namespace hanimcap::pipeline {
namespace {

// The subject given, wearing the marker set given if one is, or the default body wearing the marker
// set.
hanim::Subject ReadLiveSubject(const LiveSessionOptions& options) {
  hanim::Subject subject;
  if (options.subject_file.empty()) {
    subject.name = "nominal";
    subject.markers = hanim::ReadMarkerSet(options.markers_file);
  } else {
    subject = hanim::ReadSubject(options.subject_file);
    if (!options.markers_file.empty()) subject.markers = hanim::ReadMarkerSet(options.markers_file);
  }
  if (subject.markers.tags.empty())
    throw OptionError("markers", "live: give --markers (or a --subject wearing a marker set)");
  return subject;
}

// The motion in every format, and the solver's figures, in `dir`.
void WriteLiveMotion(const std::string& dir, const hanim::Subject& subject, const solve::MotionSolution& solution,
                     const LiveStats& s) {
  const hanim::Body body = hanim::MakeBody(subject);
  MotionWriteOptions write;
  for (const char* name : {"motion.json", "motion.bvh", "motion.x3d"})
    WriteMotionFile(dir + "/" + name, body, &solution.motion, write);
  const nlohmann::json stats = {{"instants", s.instants},
                                {"solved", s.solved},
                                {"pushed", s.pushed},
                                {"skipped", s.skipped},
                                {"late", s.late},
                                {"undecodable", s.undecodable},
                                {"latency_ms", s.latency_ms},
                                {"max_latency_ms", s.max_latency_ms},
                                {"detect_ms_per_frame", s.detect_ms_per_frame},
                                {"solve_ms_per_frame", s.solve_ms_per_frame},
                                {"rms_px", s.rms_px},
                                {"predicted_searched", s.predicted_searched},
                                {"predicted_kept", s.predicted_kept},
                                {"predict_ms_per_frame", s.predict_ms_per_frame}};
  util::WriteTextFileAtomically(dir + "/stats.json", stats.dump(2) + "\n");
}

}  // namespace

LiveSession RecordLiveSession(const LiveSessionOptions& options) {
  const calib::Rig rig = calib::ReadRig(options.rig_file);
  const hanim::Subject subject = ReadLiveSubject(options);
  RecordOptions record = options.record;
  record.rig_file = options.rig_file;
  record.markers_file = options.markers_file;
  std::unique_ptr<LiveSolver> solver;
  record.on_open = [&](const std::vector<capture::CameraInfo>& cameras) {
    solver = std::make_unique<LiveSolver>(rig, subject, cameras, options.solve);
  };
  record.on_frame = [&](int camera, const capture::Frame& frame) { solver->Push(camera, frame); };
  record.status = [&] {
    const LiveStats s = solver->stats();
    return fmt::format("solved {}/{} latency {:.0f} ms skipped {}", s.solved, s.instants, s.latency_ms, s.skipped);
  };
  if (options.on_tick)
    record.on_tick = [&] {
      if (solver) options.on_tick(*solver);
    };
  if (options.on_ready) options.on_ready();
  LiveSession out;
  out.recorded = RecordSession(record);
  out.solution = solver->Finish();
  out.stats = solver->stats();
  out.motion_dir = record.out + "/live";
  WriteLiveMotion(out.motion_dir, subject, out.solution, out.stats);
  return out;
}

}  // namespace hanimcap::pipeline
