// hanimcap record DEV... --out SESSION: several webcams (or fake cameras) into a session, one
// thread per camera, MJPEG frames written as the cameras sent them; Ctrl-C stops cleanly. And
// hanimcap live DEV... --rig --markers --out SESSION: the same recording, solved while it runs
// (pipeline/live_session.h), with a preview window where there is a display, the motion written into
// SESSION/live/.
#include <signal.h>
#include <stdlib.h>

#include <atomic>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/highgui.hpp>

#include "pipeline/live_session.h"
#include "pipeline/record_session.h"
#include "report/live_preview.h"
#include "tools/commands.h"
#include "tools/terminal_observer.h"
#include "util/version.h"

namespace hanimcap::cli {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

void OnSignal(int) { g_stop = true; }

// What record and live ask of the cameras.
struct Args {
  std::vector<std::string> devices;
  std::vector<std::string> names;
  std::string out;
  std::string size = "1280x720";
  double fps = 30;
  double exposure_us = 0;
  int gain = -1;
  int buffers = 6;
  double duration = 0;
  bool no_mocap_controls = false;
  bool quiet = false;
};

void PrintCamera(const pipeline::CameraRecording& c) {
  const capture::V4L2Granted& g = c.granted;
  std::fprintf(stderr, "%s: %s (%s) %s %dx%d at %.4g fps, %d buffers\n", c.name.c_str(), c.device.c_str(),
               g.card.c_str(), capture::PixelFormatName(g.format), g.width, g.height, g.fps, g.buffers);
  for (const std::string& note : g.notes) std::fprintf(stderr, "  note: %s\n", note.c_str());
}

pipeline::RecordOptions MakeRecordOptions(const Args& args) {
  pipeline::RecordOptions o;
  o.devices = args.devices;
  o.names = args.names;
  o.out = args.out;
  ParseFrameSize(args.size, &o.camera.width, &o.camera.height);
  o.camera.fps = args.fps;
  if (args.exposure_us > 0) o.camera.exposure_us = args.exposure_us;
  if (args.gain >= 0) o.camera.gain = args.gain;
  o.camera.buffers = args.buffers;
  o.camera.mocap_controls = !args.no_mocap_controls;
  o.duration_s = args.duration;
  o.stop = &g_stop;
  return o;
}

// The first Ctrl-C stops the recording cleanly; a second one (SA_RESETHAND) kills at once, which
// still loses nothing but the frame being written.
void CatchStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// Prints what each camera did; throws when the recording fell short.
void Report(const pipeline::RecordResult& r, const std::string& out) {
  for (const pipeline::CameraRecording& c : r.cameras) {
    PrintCamera(c);
    std::fprintf(
        stderr, "  %llu frames written, %llu dropped, %llu error frames, %llu truncated, %.3f ms CPU per frame%s%s\n",
        static_cast<unsigned long long>(c.written), static_cast<unsigned long long>(c.stats.dropped),
        static_cast<unsigned long long>(c.stats.error_frames), static_cast<unsigned long long>(c.stats.truncated_jpeg),
        c.written > 0 ? 1e3 * c.cpu_seconds / static_cast<double>(c.written) : 0.0,
        c.error.empty() ? "" : "\n  STOPPED: ", c.error.c_str());
  }
  std::fprintf(stderr, "%s: %.1f s, %.1f MB; %d frame sets (%d with every camera), skew mean %.2f ms, max %.2f ms\n",
               out.c_str(), r.seconds, 1e-6 * static_cast<double>(r.bytes), r.sync.sets, r.sync.complete,
               1e-6 * r.sync.mean_skew_ns, 1e-6 * static_cast<double>(r.sync.max_skew_ns));
  if (!r.writer_error.empty())
    throw std::runtime_error("writing the session failed: " + r.writer_error + "; everything before it is kept in " +
                             out);
  if (!r.ok())
    throw std::runtime_error(
        fmt::format("a camera stopped early (see above); {} holds everything recorded, and "
                    "the other cameras' frames to the end",
                    out));
}

void Record(const Args& args) {
  pipeline::RecordOptions o = MakeRecordOptions(args);
  CatchStopSignals();
  if (!args.quiet)
    std::fprintf(stderr, "recording %zu cameras into %s (Ctrl-C stops)\n", args.devices.size(), args.out.c_str());
  const TerminalObserver terminal(args.quiet);
  o.observer = terminal.observer();
  Report(pipeline::RecordSession(o), args.out);
}

struct LiveArgs {
  Args capture;
  std::string rig;
  std::string markers;
  std::string subject;
  bool no_preview = false;
  bool no_predicted_sightings = false;
};

bool HaveDisplay() { return getenv("DISPLAY") || getenv("WAYLAND_DISPLAY"); }

void Live(const LiveArgs& args) {
  pipeline::LiveSessionOptions o;
  o.record = MakeRecordOptions(args.capture);
  o.record.created_by = util::CreatedBy("live");
  o.rig_file = args.rig;
  o.markers_file = args.markers;
  o.subject_file = args.subject;
  o.solve.predicted_sightings = !args.no_predicted_sightings;
  const bool preview = !args.no_preview && HaveDisplay();
  if (preview) {
    cv::namedWindow("hanimcap live", cv::WINDOW_AUTOSIZE);  // the mosaic at its own size (at most 1600 px wide)
    o.on_tick = [](const pipeline::LiveSolver& solver) {
      cv::imshow("hanimcap live", report::PreviewMosaic(report::DrawLivePreview(solver)));
      const int key = cv::waitKey(1);
      if (key == 'q' || key == 27) g_stop = true;  // q or Esc, as Ctrl-C
    };
  }
  CatchStopSignals();
  o.on_ready = [&] {
    if (!args.capture.quiet)
      std::fprintf(stderr, "live: %zu cameras into %s (%s)\n", o.record.devices.size(), o.record.out.c_str(),
                   preview ? "q in the preview or Ctrl-C stops" : "Ctrl-C stops");
  };
  const TerminalObserver terminal(args.capture.quiet);
  o.record.observer = terminal.observer();
  const pipeline::LiveSession live = pipeline::RecordLiveSession(o);
  if (preview) cv::destroyAllWindows();
  const pipeline::LiveStats& s = live.stats;
  if (!args.capture.quiet)
    std::fprintf(
        stderr,
        "live: %d instants, %d solved (%d frames skipped by the solver, every frame recorded); latency %.0f ms "
        "mean, %.0f ms max; reprojection RMS %.2f px; %d of %d predicted sightings found and kept (%.2f ms per "
        "instant); motion in %s/motion.{json,bvh,x3d}\n",
        s.instants, s.solved, s.skipped, s.latency_ms, s.max_latency_ms, s.rms_px, s.predicted_kept,
        s.predicted_searched, s.predict_ms_per_frame, live.motion_dir.c_str());
  Report(live.recorded, o.record.out);
}

void AddCaptureOptions(CLI::App* cmd, Args* args) {
  cmd->add_option("devices", args->devices, "Cameras: /dev/videoN, or fake:pattern / fake:SESSION@CAMERA[,key=value]")
      ->required();
  cmd->add_option("--out", args->out, "The session folder to create")->required();
  cmd->add_option("--name", args->names, "A name per camera, in order (default cam0, cam1, ...)");
  cmd->add_option("--size", args->size, "Frame size asked of every camera")->capture_default_str();
  cmd->add_option("--fps", args->fps, "Frame rate asked of every camera")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--exposure", args->exposure_us, "Manual exposure in microseconds (default: leave the camera's)");
  cmd->add_option("--gain", args->gain, "Gain (the camera's units; default: leave it)");
  cmd->add_option("--buffers", args->buffers, "Driver buffers per camera (4-8)")->capture_default_str();
  cmd->add_option("--duration", args->duration, "Seconds to record (default: until Ctrl-C)");
  cmd->add_flag("--keep-auto", args->no_mocap_controls,
                "Leave exposure priority, autofocus and auto white balance as they are");
  cmd->add_flag("--quiet", args->quiet, "No status line");
}

}  // namespace

void AddRecordCommand(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("record", "Record webcams (V4L2) into a session, one thread per camera");
  AddCaptureOptions(cmd, args.get());
  cmd->callback([args] { Record(*args); });
}

void AddLiveCommand(CLI::App& app) {
  auto args = std::make_shared<LiveArgs>();
  CLI::App* cmd = app.add_subcommand("live", "Record webcams and solve the motion while recording, with a preview");
  AddCaptureOptions(cmd, &args->capture);
  cmd->add_option("--rig", args->rig, "Calibrated rig (rig.yaml from `hanimcap calibrate`)")->required();
  cmd->add_option("--markers", args->markers, "Marker set (markers.yaml)");
  cmd->add_option("--subject", args->subject, "Subject (subject.yaml from `hanimcap calibrate-subject`)");
  cmd->add_flag("--no-preview", args->no_preview, "No preview window even where there is a display");
  cmd->add_flag("--no-predicted-sightings", args->no_predicted_sightings,
                "Solve from the detections alone: no search for the tags the body model predicts");
  cmd->callback([args] { Live(*args); });
}

}  // namespace hanimcap::cli
