// hanimcap calibrate SESSION --board B --out RIG.yaml: a rig file from a recorded calibration
// session. The board's tags are detected in every frame, each camera's intrinsics are calibrated
// from its views of the board (calib/intrinsics.h), then the cameras' poses by a bundle adjustment
// over the views that several cameras share (calib/rig_calibration.h), in the world of the board
// lying on the floor during the session's last seconds, or of one camera.
//
// Exit codes: 1 when a camera cannot be calibrated (too few views of the board) or the board file is
// bad: nothing is written, and the message says which camera and what to record. A camera that has
// its intrinsics but shares no view with the others is left out of the rig with a WARNING (stderr,
// and at the top of the report) and the others' rig is written, exit 0: it is what a person
// calibrating camera by camera needs to see progress, and a rig with one camera missing is still
// usable for the others; rig.yaml lists the cameras it holds.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "calib/rig.h"
#include "pipeline/session_calibration.h"
#include "report/calibration_report.h"
#include "tools/commands.h"
#include "tools/terminal_observer.h"

namespace hanimcap::cli {
namespace {

constexpr double kRadToDeg = 180 / 3.14159265358979323846;

struct Args {
  std::string session;
  std::string board;
  std::string out;
  std::string report;
  std::string model = "pinhole-radtan";
  bool k3 = false;
  std::string world = "floor";
  double floor_seconds = 1;
  bool refine_intrinsics = true;
  bool quiet = false;
};

void Warn(const std::string& line) { std::fprintf(stderr, "WARNING: %s\n", line.c_str()); }

std::string WithStd(double value, double std, int decimals) {
  return std::isfinite(std) ? fmt::format("{:.{}f} +- {:.{}f}", value, decimals, std, decimals)
                            : fmt::format("{:.{}f} +- undetermined", value, decimals);
}

void PrintSummary(const pipeline::SessionCalibration& r, const std::string& rig_file, const std::string& report_dir) {
  const calib::Rig& rig = r.rig;
  const pipeline::BoardDetection& d = r.detection;
  std::printf("hanimcap calibrate: %s: %d frames from %zu cameras, %zu board views, %d undecodable frames\n",
              r.session.c_str(), d.stats.frames, r.camera_names.size(), d.views.size(), d.stats.undecodable);
  for (size_t c = 0; c < r.intrinsics.size(); ++c) {
    const calib::IntrinsicsResult& in = *r.intrinsics[c];
    std::printf("%s (%dx%d, %s): RMS %.3f px, %zu of %d board views used, %d of %d corners rejected as outliers\n",
                in.camera.name.c_str(), in.camera.width, in.camera.height, calib::CameraModelName(in.camera.model),
                in.rms_px, in.used_views.size(), r.detection.views_per_camera[c], in.num_outliers, in.num_corners);
    // The values written: the rig's (refined in the bundle adjustment, unless --no-refine-intrinsics).
    const auto written = std::find_if(rig.cameras.begin(), rig.cameras.end(),
                                      [&](const calib::RigCamera& rc) { return rc.camera.name == in.camera.name; });
    const calib::Camera& cam = written != rig.cameras.end() ? written->camera : in.camera;
    const std::array<double, 4> istd =
        written != rig.cameras.end() && written->intrinsics_std ? *written->intrinsics_std : in.intrinsics_std;
    const std::array<double, 5> dstd =
        written != rig.cameras.end() && written->distortion_std ? *written->distortion_std : in.distortion_std;
    std::printf("  fx %s  fy %s  cx %s  cy %s px (1 sigma)\n", WithStd(cam.fx(), istd[0], 2).c_str(),
                WithStd(cam.fy(), istd[1], 2).c_str(), WithStd(cam.cx(), istd[2], 2).c_str(),
                WithStd(cam.cy(), istd[3], 2).c_str());
    std::string dist;
    for (int k = 0; k < cam.num_distortion(); ++k) dist += (k ? "  " : "") + WithStd(cam.distortion[k], dstd[k], 5);
    std::printf("  distortion %s\n", dist.c_str());
    std::printf("  projection uncertainty at %.0f m: up to %.3f px\n",
                calib::IntrinsicsOptions{}.uncertainty_distance_m, in.max_projection_std_px);
    for (const std::string& a : in.advice) std::printf("  advice: %s\n", a.c_str());
  }
  const calib::RigCalibrationResult& rc = r.rig_calibration;
  std::printf("rig: world %s, %d instants (%d on the floor), %d views, RMS %.3f px, %s\n",
              r.world == "floor" ? "= the floor board" : ("= camera " + r.world).c_str(), rc.num_instants,
              rc.num_floor_instants, rc.num_views, rc.rms_px, rc.converged ? "converged" : "NOT converged");
  for (const calib::RigCameraStatistics& s : rc.cameras) {
    std::string line = fmt::format("  {}: {} views, RMS {:.3f} px", s.name, s.num_views, s.rms_px);
    if (s.position_std_m && s.rotation_std_rad) {
      const Eigen::Vector3d p = *s.position_std_m * 1e3, q = *s.rotation_std_rad * kRadToDeg;
      line += fmt::format(", position std (x y z) {:.2f} {:.2f} {:.2f} mm, rotation std {:.3f} {:.3f} {:.3f} deg",
                          p.x(), p.y(), p.z(), q.x(), q.y(), q.z());
    }
    std::printf("%s\n", line.c_str());
  }
  std::printf("wrote %s (%zu of %zu cameras)%s\n", rig_file.c_str(), rig.cameras.size(), r.camera_names.size(),
              report_dir.empty() ? "" : (" and " + report_dir + "/index.html").c_str());
}

void Run(const Args& args) {
  calib::CameraModel model;
  if (!calib::ParseCameraModel(args.model, &model))
    throw UsageError("--model " + args.model + ": not a camera model (pinhole-radtan, fisheye-equidistant)");
  if (args.k3 && model != calib::CameraModel::kPinholeRadtan)
    throw UsageError("--k3 is for the pinhole-radtan model (the fisheye model always has its 4 coefficients)");

  pipeline::SessionCalibrationOptions options;
  options.intrinsics.model = model;
  options.intrinsics.fit_k3 = args.k3;
  options.world = args.world;
  options.floor_seconds = args.floor_seconds;
  options.refine_intrinsics = args.refine_intrinsics;
  const TerminalObserver terminal(args.quiet);
  options.observer = terminal.observer();
  const pipeline::SessionCalibration result = pipeline::CalibrateSession(args.session, args.board, options);
  calib::WriteRig(result.rig, args.out);
  if (!args.report.empty()) {
    options.observer.Stage("calibrate: report " + args.report + "/index.html");
    report::WriteCalibrationReport(result, args.out, args.report);
  }
  if (!args.quiet) PrintSummary(result, args.out, args.report);
  std::fflush(stdout);  // the warnings come last, also when stdout is a pipe
  for (const std::string& w : result.warnings) Warn(w);
}

}  // namespace

void AddCalibrateCommand(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Calibrate a rig from a session of a calibration board: every camera's intrinsics and pose (writes rig.yaml)");
  cmd->add_option("SESSION", args->session, "Session folder")->required();
  cmd->add_option("--board", args->board,
                  "Board file (board.yaml, or a Kalibr aprilgrid.yaml); e.g. calib/boards/a3.yaml")
      ->required();
  cmd->add_option("--out", args->out, "Rig file to write (rig.yaml)")->required();
  cmd->add_option("--report", args->report, "Folder for the HTML report (index.html and one coverage map per camera)");
  cmd->add_option("--model", args->model, "Camera model: pinhole-radtan or fisheye-equidistant")->capture_default_str();
  cmd->add_flag("--k3", args->k3, "Pinhole: estimate the radial coefficient k3 too (wide lenses only)");
  cmd->add_option(
         "--world", args->world,
         "World frame: floor (the board lying face up on the floor at the end of the session) or a camera's name")
      ->capture_default_str();
  cmd->add_option("--floor-seconds", args->floor_seconds,
                  "How long the board lies on the floor at the end of the session")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--refine-intrinsics,!--no-refine-intrinsics", args->refine_intrinsics,
                "Refine every camera's intrinsics in the bundle adjustment too, from all cameras' views at once (the "
                "default; --no-refine-intrinsics keeps each camera's own calibration)");
  cmd->add_flag("--quiet", args->quiet, "No progress display, no stage lines and no summary (warnings still)");
  cmd->callback([args] { Run(*args); });
}

}  // namespace hanimcap::cli
