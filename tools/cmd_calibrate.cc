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
#include <cmath>
#include <cstdio>
#include <future>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "calib/board.h"
#include "calib/board_view.h"
#include "calib/intrinsics.h"
#include "calib/rig.h"
#include "calib/rig_calibration.h"
#include "capture/apriltag_family.h"
#include "capture/detect_pipeline.h"
#include "tools/calibration_report.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace hanimcap {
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
  bool refine_intrinsics = false;
  bool quiet = false;
};

// A short line on stderr for each step after the detection (the progress display's place).
void Stage(bool quiet, const std::string& line) {
  if (!quiet) std::fprintf(stderr, "calibrate: %s\n", line.c_str());
}

void Warn(const std::string& line) { std::fprintf(stderr, "WARNING: %s\n", line.c_str()); }

// The board views, their t_ns on one clock for all cameras (see AlignClocks).
struct Detection {
  std::vector<calib::BoardView> views;   // all cameras, in the session's order
  std::vector<int> views_per_camera;
  std::vector<int64_t> last_t_ns;        // per camera, of its last frame (decoded or not)
  std::vector<bool> any_frame;
  std::vector<int64_t> clock_shift_ns;   // per camera, added to its device timestamps
  capture::DetectPipelineStats stats;
};

int64_t Median(std::vector<int64_t> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Views of several cameras are matched by time, but each camera stamps its frames by its own clock
// (V4L2 device timestamps; rendered sessions give each camera an offset of up to 50 ms, more than
// a frame at 30 fps). The host's timestamps share one clock but carry the USB latency's jitter, so
// each camera's device clock is moved onto the host's by the median of (host - device) over its
// frames: device precision, host alignment (to the difference of the cameras' mean latencies).
void AlignClocks(const std::vector<std::vector<int64_t>>& host_minus_device, Detection* d) {
  for (size_t c = 0; c < host_minus_device.size(); ++c) d->clock_shift_ns.push_back(Median(host_minus_device[c]));
  for (calib::BoardView& v : d->views) v.t_ns += d->clock_shift_ns[v.camera];
  for (size_t c = 0; c < d->last_t_ns.size(); ++c) d->last_t_ns[c] += d->clock_shift_ns[c];
}

Detection DetectBoard(capture::SessionReader& reader, const calib::Board& board, bool quiet) {
  capture::DetectPipelineOptions options;
  options.tracker.detector.family = board.family;
  const size_t n = reader.cameras().size();
  Detection d;
  d.views_per_camera.assign(n, 0);
  d.last_t_ns.assign(n, 0);
  d.any_frame.assign(n, false);
  std::vector<std::vector<int64_t>> host_minus_device(n);
  Progress progress("detect", quiet);
  d.stats = capture::DetectSession(
      reader, options,
      [&](const capture::FrameDetections& frame, const capture::Frame& data) {
        if (data.host_t_ns != 0) host_minus_device[frame.camera].push_back(data.host_t_ns - data.t_ns);
        if (!d.any_frame[frame.camera] || frame.t_ns > d.last_t_ns[frame.camera]) d.last_t_ns[frame.camera] = frame.t_ns;
        d.any_frame[frame.camera] = true;
        if (std::optional<calib::BoardView> view = calib::ExtractBoardView(board, frame)) {
          view->camera = frame.camera;
          ++d.views_per_camera[frame.camera];
          d.views.push_back(std::move(*view));
        }
      },
      [&](int done, int total) { progress.Update(done, total); });
  progress.Finish();
  AlignClocks(host_minus_device, &d);
  return d;
}

// The floor frames: per camera (their clocks need not agree), those taken in the last
// `floor_seconds` before the recording ended, which is about half a frame period after the
// camera's last frame. Counting from the last frame itself would take in, at a low frame rate, a
// frame in which the board is still being put down. Returns the seqs for RigCalibrationOptions;
// *rig_views drops any view outside its camera's window whose seq is among them (cameras whose
// seq counters are far apart), since CalibrateRig would take its instant for a floor one.
std::vector<uint64_t> FloorSeqs(const Detection& d, const std::vector<capture::CameraInfo>& cameras, double floor_seconds,
                                std::vector<calib::BoardView>* rig_views, int* dropped) {
  std::vector<int64_t> start(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    const double half_period = cameras[c].fps > 0 ? 0.5 / cameras[c].fps : 0;
    start[c] = d.last_t_ns[c] - std::llround((floor_seconds - half_period) * 1e9);
  }
  auto on_floor = [&](const calib::BoardView& v) { return v.t_ns > start[v.camera]; };
  std::set<uint64_t> seqs;
  for (const calib::BoardView& v : d.views)
    if (on_floor(v)) seqs.insert(v.seq);
  *dropped = 0;
  for (const calib::BoardView& v : d.views) {
    if (!on_floor(v) && seqs.count(v.seq)) {
      ++*dropped;
      continue;
    }
    rig_views->push_back(v);
  }
  return {seqs.begin(), seqs.end()};
}

// The message of a library exception without the function's name in front ("CalibrateRig: ...").
std::string Reason(const std::exception& e) {
  std::string s = e.what();
  const size_t colon = s.find(": ");
  if (colon != std::string::npos && s.find(' ') > colon && s.substr(0, colon).find("Calibrate") == 0) s.erase(0, colon + 2);
  return s;
}

// Each camera's intrinsics, one thread per camera. A camera that cannot be calibrated ends the
// command, after all were tried, with every such camera's reason.
std::vector<std::optional<calib::IntrinsicsResult>> CalibrateCameras(const calib::Board& board, const Detection& d,
                                                                     const std::vector<capture::CameraInfo>& cameras,
                                                                     const calib::IntrinsicsOptions& options, bool quiet) {
  std::vector<std::future<calib::IntrinsicsResult>> jobs;
  for (size_t c = 0; c < cameras.size(); ++c) {
    std::vector<calib::BoardView> views;
    for (const calib::BoardView& v : d.views)
      if (v.camera == static_cast<int>(c)) views.push_back(v);
    jobs.push_back(std::async(std::launch::async, [&board, &options, camera = cameras[c], views = std::move(views)] {
      calib::IntrinsicsResult r = calib::CalibrateIntrinsics(board, views, camera.width, camera.height, options);
      r.camera.name = camera.name;
      return r;
    }));
  }
  std::vector<std::optional<calib::IntrinsicsResult>> results(cameras.size());
  std::string failures;
  for (size_t c = 0; c < cameras.size(); ++c) {
    try {
      results[c] = jobs[c].get();
      Stage(quiet, fmt::format("intrinsics of {}: RMS {:.3f} px from {} of {} views", cameras[c].name, results[c]->rms_px,
                               results[c]->used_views.size(), d.views_per_camera[c]));
    } catch (const std::exception& e) {
      failures += fmt::format("\n  camera {} ({} frames show the board): {}", cameras[c].name, d.views_per_camera[c], Reason(e));
    }
  }
  if (!failures.empty())
    throw std::runtime_error("cannot calibrate the intrinsics of every camera; nothing written:" + failures);
  return results;
}

std::string WithStd(double value, double std, int decimals) {
  return std::isfinite(std) ? fmt::format("{:.{}f} +- {:.{}f}", value, decimals, std, decimals)
                            : fmt::format("{:.{}f} +- undetermined", value, decimals);
}

void PrintSummary(const CalibrationReport& r, const calib::Rig& rig, const Detection& d, const std::string& report_dir) {
  std::printf("hanimcap calibrate: %s: %d frames from %zu cameras, %zu board views, %d undecodable frames\n",
              r.session.c_str(), d.stats.frames, r.camera_names.size(), d.views.size(), d.stats.undecodable);
  for (size_t c = 0; c < r.intrinsics.size(); ++c) {
    const calib::IntrinsicsResult& in = *r.intrinsics[c];
    const calib::Camera& cam = in.camera;
    std::printf("%s (%dx%d, %s): RMS %.3f px, %zu of %d board views used, %d of %d corners rejected as outliers\n",
                cam.name.c_str(), cam.width, cam.height, calib::CameraModelName(cam.model), in.rms_px, in.used_views.size(),
                r.board_views[c], in.num_outliers, in.num_corners);
    std::printf("  fx %s  fy %s  cx %s  cy %s px (1 sigma)\n", WithStd(cam.fx(), in.intrinsics_std[0], 2).c_str(),
                WithStd(cam.fy(), in.intrinsics_std[1], 2).c_str(), WithStd(cam.cx(), in.intrinsics_std[2], 2).c_str(),
                WithStd(cam.cy(), in.intrinsics_std[3], 2).c_str());
    std::string dist;
    for (int k = 0; k < cam.num_distortion(); ++k)
      dist += (k ? "  " : "") + WithStd(cam.distortion[k], in.distortion_std[k], 5);
    std::printf("  distortion %s\n", dist.c_str());
    std::printf("  projection uncertainty at %.0f m: up to %.3f px\n", calib::IntrinsicsOptions{}.uncertainty_distance_m,
                in.max_projection_std_px);
    for (const std::string& a : in.advice) std::printf("  advice: %s\n", a.c_str());
  }
  const calib::RigCalibrationResult& rc = r.rig;
  std::printf("rig: world %s, %d instants (%d on the floor), %d views, RMS %.3f px, %s\n",
              r.world == "floor" ? "= the floor board" : ("= camera " + r.world).c_str(), rc.num_instants,
              rc.num_floor_instants, rc.num_views, rc.rms_px, rc.converged ? "converged" : "NOT converged");
  for (const calib::RigCameraStatistics& s : rc.cameras) {
    std::string line = fmt::format("  {}: {} views, RMS {:.3f} px", s.name, s.num_views, s.rms_px);
    if (s.position_std_m && s.rotation_std_rad) {
      const Eigen::Vector3d p = *s.position_std_m * 1e3, q = *s.rotation_std_rad * kRadToDeg;
      line += fmt::format(", position std (x y z) {:.2f} {:.2f} {:.2f} mm, rotation std {:.3f} {:.3f} {:.3f} deg", p.x(),
                          p.y(), p.z(), q.x(), q.y(), q.z());
    }
    std::printf("%s\n", line.c_str());
  }
  std::printf("wrote %s (%zu of %zu cameras)%s\n", r.rig_file.c_str(), rig.cameras.size(), r.camera_names.size(),
              report_dir.empty() ? "" : (" and " + report_dir + "/index.html").c_str());
}

void Run(const Args& args) {
  calib::CameraModel model;
  if (!calib::ParseCameraModel(args.model, &model))
    throw UsageError("--model " + args.model + ": not a camera model (pinhole-radtan, fisheye-equidistant)");
  if (args.k3 && model != calib::CameraModel::kPinholeRadtan)
    throw UsageError("--k3 is for the pinhole-radtan model (the fisheye model always has its 4 coefficients)");

  const calib::Board board = calib::ReadBoard(args.board);
  try {
    calib::CheckDecodable(board);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("board file " + args.board + ": " + e.what());
  }
  if (!capture::IsDetectableFamily(board.family))
    throw std::runtime_error("board file " + args.board + ": family " + board.family +
                             " is not one hanimcap detects (tag36h11, tagStandard41h12)");

  capture::SessionReaderOptions reader_options;
  reader_options.decode = false;  // the pipeline's workers decode, one per camera
  capture::SessionReader reader(args.session, reader_options);
  const std::vector<capture::CameraInfo>& cameras = reader.cameras();
  if (args.world != "floor" && reader.FindCamera(args.world) < 0) {
    std::string names;
    for (const capture::CameraInfo& c : cameras) names += " " + c.name;
    throw UsageError("--world " + args.world + ": neither floor nor a camera of the session (" + names.substr(1) + ")");
  }

  const Detection d = DetectBoard(reader, board, args.quiet);
  std::vector<std::string> counts;
  for (size_t c = 0; c < cameras.size(); ++c) counts.push_back(fmt::format("{} {}", cameras[c].name, d.views_per_camera[c]));
  Stage(args.quiet, fmt::format("board seen in {} frames ({}) of {}", d.views.size(), fmt::join(counts, ", "), d.stats.frames));
  std::vector<std::string> shifts;
  for (size_t c = 1; c < cameras.size(); ++c)
    shifts.push_back(fmt::format("{} {:+.1f} ms", cameras[c].name, 1e-6 * (d.clock_shift_ns[0] - d.clock_shift_ns[c])));
  if (!shifts.empty())
    Stage(args.quiet, fmt::format("device clocks against {}'s (from the host timestamps): {}", cameras[0].name, fmt::join(shifts, ", ")));

  calib::IntrinsicsOptions intrinsics_options;
  intrinsics_options.model = model;
  intrinsics_options.fit_k3 = args.k3;
  CalibrationReport report;
  report.session = args.session;
  report.board_file = args.board;
  report.board = board;
  report.rig_file = args.out;
  report.world = args.world;
  report.board_views = d.views_per_camera;
  for (const capture::CameraInfo& c : cameras) report.camera_names.push_back(c.name);
  Stage(args.quiet, fmt::format("intrinsics of {} camera{} ({})", cameras.size(), cameras.size() == 1 ? "" : "s",
                                calib::CameraModelName(model)));
  report.intrinsics = CalibrateCameras(board, d, cameras, intrinsics_options, args.quiet);

  calib::RigCalibrationOptions rig_options;
  rig_options.world = args.world;
  rig_options.refine_intrinsics = args.refine_intrinsics;
  // Half a frame period of the fastest camera at most: two frames of one camera are never one instant.
  double max_fps = 0;
  for (const capture::CameraInfo& c : cameras) max_fps = std::max(max_fps, c.fps);
  if (max_fps > 0)
    rig_options.sync_tolerance_ns = std::min<int64_t>(rig_options.sync_tolerance_ns, std::llround(0.5e9 / max_fps));
  rig_options.num_threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<calib::BoardView> rig_views;
  if (args.world == "floor") {
    int dropped = 0;
    rig_options.floor_seqs = FloorSeqs(d, cameras, args.floor_seconds, &rig_views, &dropped);
    if (dropped > 0)
      report.warnings.push_back(fmt::format(
          "{} board view{} left out of the rig: their seq is also that of another camera's floor frame (the cameras' "
          "frame counters are far apart)",
          dropped, dropped == 1 ? "" : "s"));
    Stage(args.quiet, fmt::format("floor: {} frame seqs in the last {:g} s", rig_options.floor_seqs.size(), args.floor_seconds));
  } else {
    rig_views = d.views;
  }
  std::vector<calib::Camera> initial;
  for (const auto& r : report.intrinsics) initial.push_back(r->camera);
  Stage(args.quiet, fmt::format("rig: bundle adjustment{}, world = {}", args.refine_intrinsics ? " with the intrinsics" : "",
                                args.world));
  try {
    report.rig = calib::CalibrateRig(board, initial, rig_views, rig_options);
  } catch (const std::invalid_argument& e) {
    std::string hint;
    if (args.world == "floor")
      hint = fmt::format(" (the floor frames are those of the last {:g} s of each camera: --floor-seconds; or calibrate "
                         "in a camera's frame with --world {})",
                         args.floor_seconds, cameras[0].name);
    throw std::runtime_error("cannot calibrate the rig: " + Reason(e) + hint);
  }
  const std::set<uint64_t> floor_seqs(rig_options.floor_seqs.begin(), rig_options.floor_seqs.end());
  for (size_t i = 0; i < report.rig.excluded_cameras.size(); ++i) {
    const std::string& name = report.rig.excluded_cameras[i];
    const int c = reader.FindCamera(name);
    // The floor's world is built by the cameras tied to the floor; say so when this one is not.
    const bool saw_floor = std::any_of(rig_views.begin(), rig_views.end(),
                                       [&](const calib::BoardView& v) { return v.camera == c && floor_seqs.count(v.seq); });
    report.warnings.push_back(fmt::format(
        "camera {} is NOT in the rig: {}{}. The rig file holds the other cameras. Show the board to {} and a calibrated "
        "camera at the same time, then calibrate again",
        name, report.rig.excluded_reasons[i], args.world == "floor" && !saw_floor ? ", and it did not see the board on the floor" : "",
        name));
  }
  for (const std::string& w : report.rig.warnings)
    if (w.rfind("camera ", 0) != 0) report.warnings.push_back("rig: " + w);  // cameras left out are said above

  calib::Rig rig = report.rig.rig;
  rig.created_by = "hanimcap calibrate 0.1.0";
  for (calib::RigCamera& rc : rig.cameras) {
    const calib::IntrinsicsResult& in = *report.intrinsics[reader.FindCamera(rc.camera.name)];
    if (!args.refine_intrinsics) {
      rc.intrinsics_std = in.intrinsics_std;
      rc.distortion_std = in.distortion_std;
    }
  }
  calib::WriteRig(rig, args.out);
  if (!args.report.empty()) {
    Stage(args.quiet, "report " + args.report + "/index.html");
    WriteCalibrationReport(report, args.report);
  }
  if (!args.quiet) PrintSummary(report, rig, d, args.report);
  std::fflush(stdout);  // the warnings come last, also when stdout is a pipe
  for (const std::string& w : report.warnings) Warn(w);
}

}  // namespace

void AddCalibrateCommand(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Calibrate a rig from a session of a calibration board: every camera's intrinsics and pose (writes rig.yaml)");
  cmd->add_option("SESSION", args->session, "Session folder")->required();
  cmd->add_option("--board", args->board, "Board file (board.yaml, or a Kalibr aprilgrid.yaml); e.g. calib/boards/a3.yaml")
      ->required();
  cmd->add_option("--out", args->out, "Rig file to write (rig.yaml)")->required();
  cmd->add_option("--report", args->report, "Folder for the HTML report (index.html and one coverage map per camera)");
  cmd->add_option("--model", args->model, "Camera model: pinhole-radtan or fisheye-equidistant")->capture_default_str();
  cmd->add_flag("--k3", args->k3, "Pinhole: estimate the radial coefficient k3 too (wide lenses only)");
  cmd->add_option("--world", args->world,
                  "World frame: floor (the board lying face up on the floor at the end of the session) or a camera's name")
      ->capture_default_str();
  cmd->add_option("--floor-seconds", args->floor_seconds, "How long the board lies on the floor at the end of the session")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--refine-intrinsics", args->refine_intrinsics,
                "Refine every camera's intrinsics in the bundle adjustment too (with many shared views)");
  cmd->add_flag("--quiet", args->quiet, "No progress display, no stage lines and no summary (warnings still)");
  cmd->callback([args] { Run(*args); });
}

}  // namespace hanimcap
