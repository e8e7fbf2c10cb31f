// hanimcap solve SESSION --out MOTION.{x3d,wrl,bvh,json} ... : the H-Anim motion of a recorded
// session (tools/session_solve.h), with an optional report; and hanimcap calibrate-subject SESSION
// --out subject.yaml: the subject calibration alone. Both take the same inputs.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "capture/tag_search.h"
#include "hanim/subject.h"
#include "pipeline/motion_files.h"
#include "pipeline/session_solve.h"
#include "report/solve_report.h"
#include "tools/commands.h"
#include "tools/terminal_observer.h"

namespace hanimcap::cli {
namespace {

namespace fs = std::filesystem;

struct InputArgs {
  std::string session;
  std::string rig;
  std::string markers;
  std::string subject;
  int loa = 1;
  std::vector<std::string> cameras;
  double subject_seconds = pipeline::SessionSolveOptions{}.subject_seconds;
  bool time_offsets = false;
  bool no_time_interpolation = false;
  bool no_predicted_sightings = false;
  double quad_decimate = pipeline::SessionSolveOptions{}.quad_decimate;
  double min_tag_side = solve::SubjectCalibrationOptions{}.min_tag_side_px;
  bool quiet = false;
};

void AddInputOptions(CLI::App* cmd, InputArgs* a) {
  cmd->add_option("SESSION", a->session, "Session folder (recorded or rendered)")->required();
  cmd->add_option("--rig", a->rig, "Calibrated rig (rig.yaml from `hanimcap calibrate`); default: SESSION/rig.yaml");
  cmd->add_option("--markers", a->markers,
                  "Marker set (markers.yaml); default: SESSION/markers.yaml, or the subject's");
  cmd->add_option("--subject", a->subject,
                  "Subject (subject.yaml from `hanimcap calibrate-subject`); default: the default body");
  cmd->add_option("--loa", a->loa, "H-Anim level of articulation to solve: 1 or 2")->capture_default_str();
  cmd->add_option("--camera", a->cameras, "Use only this camera of the rig (repeatable); default: all");
  cmd->add_option("--subject-seconds", a->subject_seconds, "Seconds from the start used to calibrate the subject")
      ->capture_default_str();
  cmd->add_option("--min-tag-side", a->min_tag_side,
                  "Subject calibration leaves out tags shorter than this on a side, px (their depth is biased)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag(
      "--time-offsets", a->time_offsets,
      "Also estimate each camera's time offset when calibrating the subject (rigs not hardware-synchronised)");
  cmd->add_flag("--no-time-interpolation", a->no_time_interpolation,
                "Use each camera's sightings as seen, not moved to the instant's time (free-running cameras)");
  cmd->add_flag("--no-predicted-sightings", a->no_predicted_sightings,
                "Solve from the detections alone: no search for the tags the body model predicts (for comparison)");
  cmd->add_option("--quad-decimate", a->quad_decimate,
                  "The tag detector's quad search decimation: 1 finds the most small tags; 1.5 detects faster")
      ->check(CLI::Range(1.0, 4.0))
      ->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "No progress display and no summary");
}

pipeline::SessionSolveOptions MakeOptions(const InputArgs& a) {
  if (a.loa != 1 && a.loa != 2) throw UsageError("--loa " + std::to_string(a.loa) + ": hanimcap solves LOA 1 or 2");
  if (!(a.subject_seconds > 0)) throw UsageError("--subject-seconds must be positive");
  pipeline::SessionSolveOptions o;
  o.rig_file = a.rig;
  o.markers_file = a.markers;
  o.subject_file = a.subject;
  o.loa = a.loa;
  o.cameras = a.cameras;
  o.subject_seconds = a.subject_seconds;
  o.subject_calibration.estimate_time_offsets = a.time_offsets;
  o.subject_calibration.min_tag_side_px = a.min_tag_side;
  o.quad_decimate = a.quad_decimate;
  o.interpolate_to_instant = !a.no_time_interpolation;
  o.predicted_sightings = !a.no_predicted_sightings;
  return o;
}

void PrintSubjectCalibration(const solve::SubjectCalibration& c) {
  std::printf("  subject: %d frames, reprojection RMS %.3f -> %.3f px; %zu segment scales, %zu tag mounts (%.1f s)\n",
              c.stats.frames, c.stats.rms_px_before, c.stats.rms_px_after, c.scales.size(), c.mounts.size(),
              c.stats.seconds);
  for (const solve::SegmentScaleEstimate& s : c.scales) {
    if (std::abs(s.scale - 1) > 0.01)
      std::printf("    %-14s scale %.3f +- %.3f\n", s.segment.c_str(), s.scale, s.sigma);
  }
  for (size_t k = 0; k < c.time_offset_s.size(); ++k) {
    if (c.time_offset_sigma_s[k] > 0)
      std::printf("    camera %zu time offset %+.2f +- %.2f ms\n", k, 1e3 * c.time_offset_s[k],
                  1e3 * c.time_offset_sigma_s[k]);
  }
}

// What the search at the body model's predictions found, and why the rest was not kept.
void PrintPredictedSightings(const pipeline::SessionSolve& s) {
  const pipeline::PredictedSightingStats& p = s.predicted;
  const solve::MotionSolveSummary& m = s.solution.summary;
  if (p.searched == 0) return;
  std::printf(
      "  predicted sightings: %d searched (%d more skipped after misses), %d found (%d from apriltag's quads, "
      "%d aligned), %d kept (%.2f ms per search, %d frames read back in %.1f s)\n",
      p.searched, m.predictions_skipped, p.found_quad + p.found_aligned, p.found_quad, p.found_aligned, m.predicted,
      1e3 * p.search_seconds / p.searched, p.frames_decoded, p.decode_seconds);
  std::vector<std::string> not_kept;
  for (int f = 1; f < capture::kNumSearchFailures; ++f)
    if (p.failed[f] > 0)
      not_kept.push_back(fmt::format("{} {}", p.failed[f], capture::SearchFailureName(capture::SearchFailure(f))));
  if (m.predicted_dropped > 0)
    not_kept.push_back(fmt::format("{} refused or dropped by the re-solve", m.predicted_dropped));
  if (!not_kept.empty()) std::printf("    not kept: %s\n", fmt::format("{}", fmt::join(not_kept, ", ")).c_str());
}

void PrintSummary(const std::string& session, const pipeline::SessionSolve& s) {
  const solve::MotionSolveSummary& m = s.solution.summary;
  std::printf("hanimcap solve: %s: %d frames from %zu camera%s, LOA %d (%d joints)\n", session.c_str(), m.frames,
              s.rig.cameras.size(), s.rig.cameras.size() == 1 ? "" : "s", s.solution.motion.loa,
              s.solution.motion.frames.empty() ? 0 : static_cast<int>(s.solution.motion.frames[0].rotations.size()));
  std::printf("  %d solved, %d initialised, %d bridged (too few tags; interpolated, confidence stated per frame)\n",
              m.solved, m.initialised, m.bridged);
  std::printf("  reprojection RMS %.3f px; %.2f ms per frame solved (one core), detection %.1f s, total %.1f s\n",
              m.rms_px, m.ms_per_frame, s.detect_seconds, s.seconds);
  PrintPredictedSightings(s);
  if (s.grouping.unknown_tags > 0)
    std::printf("  %d detections of tags not in the marker set ignored\n", s.grouping.unknown_tags);
}

}  // namespace

void AddSolveCommand(CLI::App& app) {
  struct Args {
    InputArgs in;
    std::vector<std::string> outs;
    std::string report;
    std::string subject_out;
    bool calibrate_subject = false;
    bool smooth = false;
    std::string hanim;
    std::string sightings_out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("solve", "Solve the H-Anim motion of a session (writes X3D, VRML, BVH or JSON)");
  AddInputOptions(cmd, &args->in);
  cmd->add_option("--out", args->outs, "Motion file to write: .x3d, .wrl, .bvh or .json (repeatable)")->required();
  cmd->add_option("--report", args->report, "Folder for the HTML report (plots, overlay images and videos)");
  cmd->add_flag("--calibrate-subject", args->calibrate_subject,
                "Calibrate the subject (segment scales, tag mounts) from the session's first seconds first");
  cmd->add_option("--subject-out", args->subject_out, "Write the subject solved with (subject.yaml)");
  cmd->add_flag("--smooth", args->smooth, "A smoothing pass over the whole motion after the per-frame solve");
  cmd->add_option("--hanim", args->hanim, "Joint names in the files: 1.1 or 2.0 (default: per format)");
  cmd->add_option("--sightings-out", args->sightings_out,
                  "Write every sighting the solve used (tags.jsonl format, each with its source)");
  cmd->callback([args] {
    pipeline::SessionSolveOptions options = MakeOptions(args->in);
    options.calibrate_subject = args->calibrate_subject;
    options.motion.smoothing.enabled = args->smooth;
    pipeline::MotionWriteOptions write;
    write.naming = pipeline::ParseNaming(args->hanim);
    for (const std::string& out : args->outs) {
      const std::string ext = fs::path(out).extension().string();
      if (ext != ".x3d" && ext != ".wrl" && ext != ".bvh" && ext != ".json")
        throw UsageError("--out " + out + ": the motion is written as .x3d, .wrl, .bvh or .json");
    }
    const TerminalObserver terminal(args->in.quiet);
    options.observer = terminal.observer();
    const pipeline::SessionSolve s = pipeline::SolveSession(args->in.session, options);
    const hanim::Body body = hanim::MakeBody(s.subject);
    write.scene.info = {"authorName=hanimcap solve", "session=" + fs::path(args->in.session).filename().string()};
    for (const std::string& out : args->outs) pipeline::WriteMotionFile(out, body, &s.solution.motion, write);
    if (!args->subject_out.empty()) hanim::WriteSubject(s.subject, args->subject_out);
    if (!args->sightings_out.empty()) pipeline::WriteSolvedSightings(s, args->sightings_out);
    if (!args->report.empty()) {
      report::SolveReportOptions report;
      report.observer = options.observer;
      report::WriteSolveReport(args->report, args->in.session, s, report);
    }
    if (args->in.quiet) return;
    PrintSummary(args->in.session, s);
    if (s.subject_calibration) PrintSubjectCalibration(*s.subject_calibration);
    for (const std::string& out : args->outs) std::printf("  wrote %s\n", out.c_str());
    if (!args->subject_out.empty()) std::printf("  wrote %s\n", args->subject_out.c_str());
    if (!args->sightings_out.empty()) std::printf("  wrote %s\n", args->sightings_out.c_str());
    if (!args->report.empty()) std::printf("  report: %s/index.html\n", args->report.c_str());
  });
}

void AddCalibrateSubjectCommand(CLI::App& app) {
  struct Args {
    InputArgs in;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate-subject",
      "Calibrate the subject's proportions and tag mounts from a session's first seconds (subject.yaml)");
  AddInputOptions(cmd, &args->in);
  cmd->add_option("--out", args->out, "Subject file to write (subject.yaml)")->required();
  cmd->callback([args] {
    pipeline::SessionSolveOptions options = MakeOptions(args->in);
    options.calibrate_subject = true;
    options.solve_motion = false;
    const TerminalObserver terminal(args->in.quiet);
    options.observer = terminal.observer();
    const pipeline::SessionSolve s = pipeline::SolveSession(args->in.session, options);
    hanim::WriteSubject(s.subject, args->out);
    if (args->in.quiet) return;
    std::printf("hanimcap calibrate-subject: %s\n", args->in.session.c_str());
    PrintSubjectCalibration(*s.subject_calibration);
    std::printf("  wrote %s\n", args->out.c_str());
  });
}

}  // namespace hanimcap::cli
