#include "bench/calibration_bench.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench/bench_session.h"
#include "bench/mrcal_peer.h"
#include "bench/opencv_chessboard.h"
#include "calib/board.h"
#include "calib/rig.h"
#include "pipeline/session_calibration.h"
#include "synth/board_render.h"
#include "synth/chessboard_render.h"
#include "util/version.h"

namespace hanimcap::bench {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

void Stage(const pipeline::Observer& observer, const std::string& line) { observer.Stage("bench calib: " + line); }

bool Wants(const CalibBenchOptions& o, const std::string& method) {
  return std::find(o.methods.begin(), o.methods.end(), method) != o.methods.end();
}

// The true rig's cameras that `estimate` holds (a method may leave cameras out), in its order.
calib::Rig Restricted(const calib::Rig& truth, const calib::Rig& estimate) {
  calib::Rig out = truth;
  out.cameras.clear();
  for (const calib::RigCamera& e : estimate.cameras) {
    const auto t = std::find_if(truth.cameras.begin(), truth.cameras.end(),
                                [&](const calib::RigCamera& c) { return c.camera.name == e.camera.name; });
    if (t == truth.cameras.end())
      throw std::runtime_error("the calibrated camera " + e.camera.name + " is not in the true rig");
    out.cameras.push_back(*t);
  }
  return out;
}

calib::RigEvaluation ScoreAligned(const calib::Rig& truth, const calib::Rig& estimate) {
  const calib::Rig t = Restricted(truth, estimate);
  if (estimate.cameras.size() >= 3) return calib::EvaluateRig(t, estimate, calib::RigAlignment::kRigid);
  calib::Rig moved = estimate;
  const Eigen::Isometry3d T = t.cameras[0].T_world_cam * estimate.cameras[0].T_world_cam.inverse();
  for (calib::RigCamera& c : moved.cameras) c.T_world_cam = T * c.T_world_cam;
  calib::RigEvaluation e = calib::EvaluateRig(t, moved, calib::RigAlignment::kNone);
  e.T_true_estimate = T;
  return e;
}

void Scored(CalibBenchResult* r, const calib::Rig& truth) {
  if (r->calibration.error.empty() && !r->calibration.rig.cameras.empty())
    r->aligned = ScoreAligned(truth, r->calibration.rig);
}

}  // namespace

const std::vector<std::string>& CalibMethodNames() {
  static const std::vector<std::string> names = {"hanimcap", "opencv-chessboard", "mrcal"};
  return names;
}

std::vector<CalibBenchResult> RunCalibBench(const CalibBenchOptions& options) {
  for (const std::string& m : options.methods) {
    if (std::find(CalibMethodNames().begin(), CalibMethodNames().end(), m) == CalibMethodNames().end())
      throw std::invalid_argument("unknown method " + m + " (hanimcap, opencv-chessboard, mrcal)");
  }
  const calib::Board board = calib::ReadBoard(options.board_file);
  const calib::Rig truth = calib::ReadRig(options.rig_file);
  const fs::path work(options.work_dir);
  fs::create_directories(work);
  const synth::BoardMotion motion = pipeline::PlanBoardSession(board, truth, options.session);
  const synth::SessionRenderOptions render_options =
      pipeline::BoardSessionRenderOptions(options.session, motion, util::CreatedBy("bench calib"));

  // Ours always runs: mrcal is given our detections.
  const fs::path aprilgrid = work / "aprilgrid";
  RenderBenchSession("bench calib", "aprilgrid", aprilgrid.string(), options.observer, render_options,
                     [&](const synth::SessionRenderOptions& o) {
                       return synth::RenderBoardSession(aprilgrid.string(), board, truth, motion, o);
                     });
  pipeline::SessionCalibrationOptions ours_options;
  ours_options.intrinsics.model = options.model;
  ours_options.observer = options.observer;
  const pipeline::SessionCalibration ours =
      pipeline::CalibrateSession(aprilgrid.string(), options.board_file, ours_options);

  std::vector<CalibBenchResult> results;
  if (Wants(options, "hanimcap")) {
    CalibBenchResult r;
    r.calibration.method = "hanimcap";
    r.calibration.rig = ours.rig;
    r.calibration.seconds = ours.seconds;
    for (const calib::RigCamera& rc : ours.rig.cameras) {
      const auto& stats = ours.rig_calibration.cameras;
      const auto s = std::find_if(stats.begin(), stats.end(), [&](const auto& c) { return c.name == rc.camera.name; });
      const int c = static_cast<int>(std::find(ours.camera_names.begin(), ours.camera_names.end(), rc.camera.name) -
                                     ours.camera_names.begin());
      r.calibration.rms_px.push_back(s != stats.end() ? s->rms_px : 0);
      r.calibration.views_used.push_back(static_cast<int>(ours.intrinsics[c]->used_views.size()));
    }
    Scored(&r, truth);
    r.floor = calib::EvaluateRig(Restricted(truth, ours.rig), ours.rig, calib::RigAlignment::kNone);
    results.push_back(std::move(r));
  }
  if (Wants(options, "opencv-chessboard")) {
    const synth::Chessboard chessboard = synth::ChessboardLike(board);
    const fs::path folder = work / "chessboard";
    RenderBenchSession("bench calib", "chessboard", folder.string(), options.observer, render_options,
                       [&](const synth::SessionRenderOptions& o) {
                         return synth::RenderChessboardSession(folder.string(), chessboard, truth, motion, o);
                       });
    Stage(options.observer, "opencv-chessboard: calibrateCamera per camera, stereoCalibrate for the poses");
    CalibBenchResult r;
    r.calibration = CalibrateChessboardWithOpenCv(folder.string(), chessboard, options.model, [&](int done, int total) {
      options.observer.Progress("opencv-chessboard", done, total);
    });
    options.observer.End("opencv-chessboard");
    r.calibration.method = "opencv-chessboard";
    Scored(&r, truth);
    results.push_back(std::move(r));
  }
  if (Wants(options, "mrcal")) {
    Stage(options.observer, "mrcal: mrcal-calibrate-cameras on hanimcap's corners");
    std::vector<calib::Camera> seeds;
    for (const auto& in : ours.intrinsics) seeds.push_back(in->camera);
    CalibBenchResult r;
    r.calibration = CalibrateWithMrcal(board, ours.detection.views, seeds, options.model, (work / "mrcal").string());
    r.calibration.method = "mrcal";
    Scored(&r, truth);
    results.push_back(std::move(r));
  }
  return results;
}

std::vector<std::string> CalibResultJson(const CalibBenchResult& r) {
  const PeerCalibration& p = r.calibration;
  if (!r.aligned)
    return {
        json{{"bench", "calib"}, {"method", p.method}, {"error", p.error.empty() ? "no camera calibrated" : p.error}}
            .dump()};
  std::vector<std::string> lines;
  json summary = {{"bench", "calib"},
                  {"method", p.method},
                  {"summary", true},
                  {"cameras", p.rig.cameras.size()},
                  {"max_focal_rel_err", 0.0},
                  {"max_principal_point_err_px", 0.0},
                  {"max_position_err_mm", 0.0},
                  {"max_rotation_err_deg", 0.0},
                  {"max_projection_err_px", 0.0},
                  {"max_rms_px", 0.0}};
  auto keep_max = [&summary](const char* key, double value) {
    summary[key] = std::max(summary[key].get<double>(), value);
  };
  for (size_t i = 0; i < r.aligned->cameras.size(); ++i) {
    const calib::CameraError& e = r.aligned->cameras[i];
    const double rms = i < p.rms_px.size() ? p.rms_px[i] : 0;
    lines.push_back(json{{"bench", "calib"},
                         {"method", p.method},
                         {"camera", e.camera},
                         {"focal_rel_err", e.focal_rel_err},
                         {"principal_point_err_px", e.principal_point_err_px},
                         {"position_err_mm", e.position_err_mm},
                         {"rotation_err_deg", e.rotation_err_deg},
                         {"projection_err_px", e.projection_err_px},
                         {"projection_rms_px", e.projection_rms_px},
                         {"rms_px", rms},
                         {"views", i < p.views_used.size() ? p.views_used[i] : 0}}
                        .dump());
    keep_max("max_focal_rel_err", e.focal_rel_err);
    keep_max("max_principal_point_err_px", e.principal_point_err_px);
    keep_max("max_position_err_mm", e.position_err_mm);
    keep_max("max_rotation_err_deg", e.rotation_err_deg);
    keep_max("max_projection_err_px", e.projection_err_px);
    keep_max("max_rms_px", rms);
  }
  if (r.floor) {
    summary["floor_tilt_deg"] = r.floor->floor_tilt_deg;
    summary["heading_err_deg"] = r.floor->heading_err_deg;
    double position = 0, rotation = 0;
    for (const calib::CameraError& e : r.floor->cameras) {
      position = std::max(position, e.position_err_mm);
      rotation = std::max(rotation, e.rotation_err_deg);
    }
    summary["floor_position_err_mm"] = position;
    summary["floor_rotation_err_deg"] = rotation;
  }
  summary["seconds"] = p.seconds;
  lines.push_back(summary.dump());
  return lines;
}

std::string CalibResultTable(const std::vector<CalibBenchResult>& results) {
  std::string t = fmt::format("{:<18} {:<6} {:>10} {:>8} {:>9} {:>8} {:>9} {:>7} {:>6}\n", "method", "camera",
                              "focal err", "pp px", "proj px", "pos mm", "rot deg", "rms px", "views");
  for (const CalibBenchResult& r : results) {
    const PeerCalibration& p = r.calibration;
    if (!r.aligned) {
      t += fmt::format("{:<18} did not run: {}\n", p.method, p.error.empty() ? "no camera calibrated" : p.error);
      continue;
    }
    for (size_t i = 0; i < r.aligned->cameras.size(); ++i) {
      const calib::CameraError& e = r.aligned->cameras[i];
      t += fmt::format("{:<18} {:<6} {:>9.4f}% {:>8.3f} {:>9.3f} {:>8.3f} {:>9.4f} {:>7.3f} {:>6}\n", p.method,
                       e.camera, 100 * e.focal_rel_err, e.principal_point_err_px, e.projection_err_px,
                       e.position_err_mm, e.rotation_err_deg, i < p.rms_px.size() ? p.rms_px[i] : 0,
                       i < p.views_used.size() ? p.views_used[i] : 0);
    }
    std::string line = fmt::format("{:<18} {:.1f} s", "", p.seconds);
    if (r.floor)
      line +=
          fmt::format("; floor tilt {:.4f} deg, heading {:.4f} deg", r.floor->floor_tilt_deg, r.floor->heading_err_deg);
    t += line + "\n";
  }
  t += "errors after a rigid alignment on the camera centres (each method's own world); proj = the largest projection "
       "difference over the image (mrcal's, rotation fitted)\n";
  return t;
}

}  // namespace hanimcap::bench
