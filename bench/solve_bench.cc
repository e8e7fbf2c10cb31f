#include "bench/solve_bench.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/bench_session.h"
#include "bench/calibration_bench.h"
#include "calib/rig.h"
#include "capture/tag_search.h"
#include "hanim/builtin_motions.h"
#include "hanim/motion_json.h"
#include "hanim/subject.h"
#include "pipeline/session_solve.h"
#include "synth/session_render.h"
#include "util/version.h"

namespace hanimcap::bench {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

void Stage(const pipeline::Observer& observer, const std::string& line) { observer.Stage("bench solve: " + line); }

hanim::Motion BenchMotion(const SolveBenchOptions& o) {
  const hanim::Skeleton skeleton = hanim::Skeleton::Build(1);
  hanim::Motion motion = hanim::BuiltinMotion("rom", skeleton, o.rom_seconds, o.fps);
  hanim::AppendMotion(&motion, hanim::BuiltinMotion("walk", skeleton, o.walk_seconds, o.fps), 0.5);
  hanim::AppendMotion(&motion, hanim::BuiltinMotion("squat", skeleton, o.squat_seconds, o.fps), 0.5);
  return motion;
}

// The motion session, rendered unless an earlier run left one to reuse.
void RenderMotionSession(const SolveBenchOptions& o, const std::string& folder, const calib::Rig& truth,
                         const hanim::MarkerSet& markers) {
  if (o.reuse && fs::is_regular_file(fs::path(folder) / "session.json")) {
    Stage(o.observer, "reusing the motion session in " + folder);
    return;
  }
  const hanim::Motion motion = BenchMotion(o);
  const hanim::Subject subject = synth::DrawSubject(markers, 1, motion.table, o.seed, o.subject);
  synth::SessionRenderOptions render;
  render.seed = o.seed;
  render.fps = o.fps;
  render.frames = motion.num_frames();
  render.jpeg_quality = o.jpeg_quality;
  render.sensor.read_noise = o.noise;
  render.created_by = util::CreatedBy("bench solve");
  RenderBenchSession("bench solve", "motion", folder, o.observer, render, [&](const synth::SessionRenderOptions& r) {
    return synth::RenderSession(folder, motion, truth, markers, subject, r);
  });
}

// The rig the solves use: calibrated from its own board session (bench calib's pipeline), or true.
calib::Rig BenchRig(const SolveBenchOptions& o, const calib::Rig& truth, SolveBenchPipeline* pipeline) {
  if (o.true_rig) return truth;
  CalibBenchOptions c;
  c.rig_file = o.rig_file;
  c.board_file = o.board_file;
  c.work_dir = (fs::path(o.work_dir) / "calib").string();
  c.session = o.calibration;
  c.session.seed = o.seed;
  c.methods = {"hanimcap"};
  c.observer = o.observer;
  const std::vector<CalibBenchResult> r = RunCalibBench(c);
  if (r.empty() || !r[0].floor) throw std::runtime_error("bench solve: the rig calibration gave no rig");
  for (const calib::CameraError& e : r[0].floor->cameras) {
    pipeline->rig_position_err_mm = std::max(pipeline->rig_position_err_mm, e.position_err_mm);
    pipeline->rig_rotation_err_deg = std::max(pipeline->rig_rotation_err_deg, e.rotation_err_deg);
  }
  return r[0].calibration.rig;
}

// Where each tag sits on its segment at rest, relative to the segment's joint centre.
std::vector<Eigen::Vector3d> TagsOnSegments(const hanim::Subject& subject) {
  const hanim::Body body = hanim::MakeBody(subject);
  std::vector<Eigen::Vector3d> out;
  for (const hanim::PlacedTag& t : hanim::PlaceTags(body, subject.markers))
    out.push_back(t.T_rest_tag.translation - body.center(t.joint));
  return out;
}

void ScoreSubject(const hanim::Subject& truth, const solve::SubjectCalibration& c, SolveBenchResult* r) {
  const hanim::Skeleton skeleton = hanim::Skeleton::Build(1);
  for (const solve::SegmentScaleEstimate& s : c.scales) {
    const auto& joints = skeleton.joints();
    const int joint = static_cast<int>(
        std::find_if(joints.begin(), joints.end(), [&](const hanim::Joint& j) { return j.segment == s.segment; }) -
        joints.begin());
    const bool has_children = std::any_of(skeleton.joints().begin(), skeleton.joints().end(),
                                          [&](const hanim::Joint& j) { return j.parent == joint; });
    if (!has_children) continue;
    const auto t = truth.segment_scales.find(s.segment);
    const double true_scale = t == truth.segment_scales.end() ? 1.0 : t->second;
    r->subject_scale_err_max = std::max(r->subject_scale_err_max, std::abs(s.scale - true_scale));
  }
  const std::vector<Eigen::Vector3d> est = TagsOnSegments(c.subject), tru = TagsOnSegments(truth);
  for (size_t i = 0; i < est.size(); ++i) r->subject_mount_err_mm += 1e3 * (est[i] - tru[i]).norm() / est.size();
  r->subject_seconds = c.stats.seconds;
}

std::string Join(const std::vector<std::string>& v) { return fmt::format("{}", fmt::join(v, ",")); }

// The session's truth: the subject, its motion and body, and every frame's tags.
struct Truth {
  std::string subject_file;
  hanim::Subject subject;
  hanim::Motion motion;
  hanim::Body body;
  std::map<std::pair<int, uint64_t>, std::vector<TruthTag>> tags;
};

hanim::Motion ReadTruthMotion(const std::string& session) {
  std::ifstream in(fs::path(session) / "truth" / "motion.json");
  return hanim::ReadMotionJson(in, session + "/truth/motion.json");
}

Truth ReadTruth(const std::string& session, const std::vector<std::string>& cameras) {
  const std::string subject_file = (fs::path(session) / "truth" / "subject.yaml").string();
  const hanim::Subject subject = hanim::ReadSubject(subject_file);
  return {subject_file, subject, ReadTruthMotion(session), hanim::MakeBody(subject),
          ReadTruthTags((fs::path(session) / "truth" / "tags.jsonl").string(), cameras)};
}

// The camera sets asked for, or all of the rig's cameras, the first two and the first one.
std::vector<std::vector<std::string>> CameraSets(const SolveBenchOptions& o, const calib::Rig& rig) {
  if (!o.camera_sets.empty()) return o.camera_sets;
  std::vector<std::string> all;
  for (const calib::RigCamera& c : rig.cameras) all.push_back(c.camera.name);
  std::vector<std::vector<std::string>> sets = {all};
  if (all.size() > 2) sets.push_back({all[0], all[1]});
  if (all.size() > 1) sets.push_back({all[0]});
  return sets;
}

SolveBenchResult Scored(const std::string& method, const std::vector<std::string>& cameras, const Truth& truth,
                        const pipeline::SessionSolve& solved) {
  SolveBenchResult r;
  r.method = method;
  r.cameras = cameras;
  r.error = solve::EvaluateMotion(truth.body, truth.motion, hanim::MakeBody(solved.subject), solved.solution.motion);
  r.summary = solved.solution.summary;
  r.predicted = solved.predicted;
  r.sightings = ScoreDetections(truth.tags, pipeline::SolvedSightings(solved));
  return r;
}

// One camera set: our solve (calibrating the subject unless the true one is asked for) and, with two
// cameras or more, triangulate-then-fit with the subject ours found, so that the comparison is of
// the two methods alone.
void SolveCameraSet(const SolveBenchOptions& o, const std::string& session, const std::string& rig_file,
                    size_t rig_cameras, const pipeline::SessionDetections& detections, const Truth& truth,
                    const std::vector<std::string>& cameras, SolveBenchReport* report) {
  pipeline::SessionSolveOptions s;
  s.rig_file = rig_file;
  s.markers_file = o.markers_file;
  s.cameras = cameras;
  s.observer = o.observer;
  s.subject_seconds = o.rom_seconds;
  s.motion.smoothing.enabled = o.smooth;
  s.predicted_sightings = o.predicted_sightings;
  if (o.true_subject) {
    s.subject_file = truth.subject_file;
    s.markers_file.clear();
  } else {
    s.calibrate_subject = true;
  }
  Stage(o.observer, "solving with " + Join(cameras));
  const pipeline::SessionSolve ours = pipeline::SolveDetections(session, detections, s);
  SolveBenchResult r = Scored("hanimcap", cameras, truth, ours);
  if (ours.subject_calibration) ScoreSubject(truth.subject, *ours.subject_calibration, &r);
  if (cameras.size() == rig_cameras) {
    const solve::MotionSolveSummary& m = ours.solution.summary;
    report->pipeline.solve_s = m.solve_seconds + m.predict_seconds;
    report->pipeline.predict_s = m.predict_seconds;
  }
  report->results.push_back(r);
  if (!o.baseline || cameras.size() < 2) return;
  const std::string subject_file =
      (fs::path(o.work_dir) / ("subject-" + std::to_string(cameras.size()) + "cams.yaml")).string();
  hanim::WriteSubject(ours.subject, subject_file);
  pipeline::SessionSolveOptions b = s;
  b.calibrate_subject = false;
  b.subject_file = subject_file;
  b.markers_file.clear();
  b.motion.smoothing.enabled = false;
  b.motion.method = solve::SolveMethod::kTriangulateThenFit;
  Stage(o.observer, "triangulate-then-fit with " + Join(cameras));
  report->results.push_back(Scored("triangulate", cameras, truth, pipeline::SolveDetections(session, detections, b)));
}

}  // namespace

SolveBenchReport RunSolveBench(const SolveBenchOptions& o) {
  const calib::Rig truth_rig = calib::ReadRig(o.rig_file);
  const hanim::MarkerSet markers = hanim::ReadMarkerSet(o.markers_file);
  const fs::path work(o.work_dir);
  fs::create_directories(work);
  SolveBenchReport report;
  const std::string session = (work / "motion").string();
  RenderMotionSession(o, session, truth_rig, markers);
  const calib::Rig rig = BenchRig(o, truth_rig, &report.pipeline);
  const std::string rig_file = (work / "rig.yaml").string();
  calib::WriteRig(rig, rig_file);
  Stage(o.observer, "detecting the subject's tags");
  const pipeline::SessionDetections detections =
      pipeline::DetectSessionTags(session, markers.tags.front().family, o.quad_decimate, o.observer);
  const Truth truth = ReadTruth(session, detections.camera_names);
  report.pipeline.images = detections.stats.frames;
  report.pipeline.detect_s = detections.seconds;
  report.pipeline.duration_s = truth.motion.DurationSeconds() + 1 / o.fps;
  for (const std::vector<std::string>& cameras : CameraSets(o, rig))
    SolveCameraSet(o, session, rig_file, rig.cameras.size(), detections, truth, cameras, &report);
  const double busy = report.pipeline.detect_s + report.pipeline.solve_s;
  report.pipeline.realtime_factor = busy > 0 ? report.pipeline.duration_s / busy : 0;
  return report;
}

std::vector<std::string> SolveBenchJson(const SolveBenchOptions& o, const SolveBenchReport& report) {
  std::vector<std::string> lines;
  for (const SolveBenchResult& r : report.results) {
    json j = {{"bench", "solve"},
              {"method", r.method},
              {"scenario", o.scenario},
              {"cameras", r.cameras.size()},
              {"camera_names", r.cameras},
              {"frames", r.summary.frames},
              {"mpjpe_mm", r.error.mpjpe_mm},
              {"joint_angle_rmse_deg", r.error.joint_angle_rmse_deg},
              {"ms_per_frame", r.summary.ms_per_frame},
              {"solved", r.summary.solved},
              {"initialised", r.summary.initialised},
              {"bridged", r.summary.bridged},
              {"rms_px", r.summary.rms_px}};
    if (r.method == "hanimcap" && !o.true_subject) {
      j["subject_scale_err_max"] = r.subject_scale_err_max;
      j["subject_mount_err_mm"] = r.subject_mount_err_mm;
      j["subject_seconds"] = r.subject_seconds;
    }
    if (r.method == "hanimcap") {
      json sightings = {{"recall_whole", r.sightings.recall_whole()},
                        {"wrong_ids", r.sightings.wrong_ids},
                        {"corner_rms_px", r.sightings.corner_rms_px()}};
      AddScoreParts(r.sightings, &sightings);
      j["sightings"] = std::move(sightings);
      const pipeline::PredictedSightingStats& p = r.predicted;
      json failed = json::object();
      for (int f = 1; f < capture::kNumSearchFailures; ++f)
        failed[capture::SearchFailureName(capture::SearchFailure(f))] = p.failed[f];
      j["predicted"] = {{"searched", p.searched},
                        {"found", p.found_quad + p.found_aligned},
                        {"kept", r.summary.predicted},
                        {"skipped", r.summary.predictions_skipped},
                        {"dropped", r.summary.predicted_dropped},
                        {"ms_per_search", p.searched > 0 ? 1e3 * p.search_seconds / p.searched : 0.0},
                        {"failed", failed},
                        {"frames_read_back", p.frames_decoded},
                        {"decode_s", p.decode_seconds},
                        {"predict_s", r.summary.predict_seconds}};
    }
    json per_joint = json::object();
    for (const solve::JointError& e : r.error.per_joint)
      per_joint[e.joint] = {{"mpjpe_mm", e.mpjpe_mm}, {"angle_rmse_deg", e.angle_rmse_deg}};
    j["per_joint"] = per_joint;
    lines.push_back(j.dump());
  }
  const SolveBenchPipeline& p = report.pipeline;
  lines.push_back(json{{"bench", "solve"},
                       {"pipeline", true},
                       {"scenario", o.scenario},
                       {"images", p.images},
                       {"duration_s", p.duration_s},
                       {"detect_s", p.detect_s},
                       {"solve_s", p.solve_s},
                       {"predict_s", p.predict_s},
                       {"realtime_factor", p.realtime_factor},
                       {"true_rig", o.true_rig},
                       {"quad_decimate", o.quad_decimate},
                       {"rig_position_err_mm", p.rig_position_err_mm},
                       {"rig_rotation_err_deg", p.rig_rotation_err_deg}}
                      .dump());
  return lines;
}

std::string SolveBenchTable(const SolveBenchReport& report) {
  std::string out = fmt::format("{:<12} {:>7} {:>7} {:>10} {:>10} {:>9} {:>8} {:>12}\n", "method", "cameras", "frames",
                                "MPJPE mm", "angle deg", "ms/frame", "bridged", "subject mm");
  for (const SolveBenchResult& r : report.results) {
    out += fmt::format("{:<12} {:>7} {:>7} {:>10.2f} {:>10.2f} {:>9.2f} {:>8} {:>12}\n", r.method, r.cameras.size(),
                       r.summary.frames, r.error.mpjpe_mm, r.error.joint_angle_rmse_deg, r.summary.ms_per_frame,
                       r.summary.bridged, r.method == "hanimcap" ? fmt::format("{:.2f}", r.subject_mount_err_mm) : "");
  }
  const SolveBenchPipeline& p = report.pipeline;
  out += fmt::format(
      "pipeline: {} images, {:.1f} s of motion; detection {:.1f} s + solve {:.1f} s (predicted sightings "
      "{:.1f} s of it): {:.2f}x real time\n",
      p.images, p.duration_s, p.detect_s, p.solve_s, p.predict_s, p.realtime_factor);
  std::vector<DetectBenchResult> used;
  for (const SolveBenchResult& r : report.results)
    if (r.method == "hanimcap") used.push_back({"sightings-" + std::to_string(r.cameras.size()) + "cams", r.sightings});
  if (!used.empty()) out += "\nthe sightings each solve used, against the rendered truth:\n" + DetectResultTable(used);
  return out;
}

}  // namespace hanimcap::bench
