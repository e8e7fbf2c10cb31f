#include "pipeline/record_session.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "capture/clock_alignment.h"
#include "capture/frame_sync.h"
#include "capture/session_writer.h"
#include "pipeline/capture_devices.h"
#include "util/cpu_time.h"
#include "util/option_check.h"
#include "util/text_file.h"

namespace hanimcap::pipeline {
namespace {

namespace fs = std::filesystem;

double ThreadSystemSeconds() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return static_cast<double>(u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_stime.tv_usec);
}

// What the status line needs of a camera, shared between its thread and the display.
struct Live {
  std::mutex mutex;
  std::deque<std::pair<int64_t, int64_t>> recent;  // (device t_ns, host_t_ns) of the last frames
  bool running = true;
  std::string error;
};

constexpr size_t kRecentFrames = 60;

int64_t Median(std::vector<int64_t> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// One camera's part of the status line: its rate over the recent frames, drops, and its skew to the
// first camera (its latest frame against the first camera's nearest, both clocks moved onto the
// host's by their recent median of host - device).
std::string CameraStatus(const std::string& name, Live& live, const capture::V4L2CameraStats& stats,
                         const std::deque<std::pair<int64_t, int64_t>>& reference, int64_t reference_shift,
                         bool is_reference) {
  std::lock_guard lock(live.mutex);
  if (!live.running) return fmt::format("{} {}", name, live.error.empty() ? "stopped" : "FAILED");
  double fps = 0;
  if (live.recent.size() > 1)
    fps = 1e9 * static_cast<double>(live.recent.size() - 1) /
          static_cast<double>(live.recent.back().first - live.recent.front().first);
  std::string skew;
  if (!is_reference && !live.recent.empty() && !reference.empty()) {
    std::vector<int64_t> d;
    for (auto& [t, host] : live.recent) d.push_back(host - t);
    const int64_t t = live.recent.back().first + Median(d);
    int64_t best = INT64_MAX;
    for (auto& [rt, rh] : reference)
      if (std::llabs(rt + reference_shift - t) < std::llabs(best)) best = t - (rt + reference_shift);
    skew = fmt::format(" {:+.1f} ms", 1e-6 * static_cast<double>(best));
  }
  return fmt::format("{} {:.1f} fps {} drop{}", name, fps, stats.dropped, skew);
}

nlohmann::json ToJson(const CameraRecording& c) {
  nlohmann::json controls = nlohmann::json::array();
  for (const capture::ControlSetting& s : c.granted.controls)
    controls.push_back({{"name", s.name}, {"asked", s.asked}, {"got", s.got}});
  nlohmann::json j = {
      {"name", c.name},
      {"device", c.device},
      {"card", c.granted.card},
      {"driver", c.granted.driver},
      {"bus_info", c.granted.bus_info},
      {"fourcc", capture::PixelFormatName(c.granted.format)},
      {"width", c.granted.width},
      {"height", c.granted.height},
      {"fps", c.granted.fps},
      {"buffers", c.granted.buffers},
      {"controls", controls},
      {"notes", c.granted.notes},
      {"frames", c.stats.frames},
      {"written", c.written},
      {"dropped", c.stats.dropped},
      {"error_frames", c.stats.error_frames},
      {"truncated_frames", c.stats.truncated_jpeg},
      {"cpu_ms_per_frame", c.written > 0 ? 1e3 * c.cpu_seconds / static_cast<double>(c.written) : 0.0},
      {"system_ms_per_frame", c.written > 0 ? 1e3 * c.system_seconds / static_cast<double>(c.written) : 0.0},
      {"error", c.error},
  };
  if (c.fake)
    j["fake_device"] = {{"dropped_no_buffer", c.fake->dropped_no_buffer},
                        {"dropped_injected", c.fake->dropped_injected}};
  return j;
}

// What the recording shares between the camera threads, the watching thread and the summary.
struct Recording {
  std::vector<CaptureDevice> devices;
  capture::SessionManifest manifest;
  RecordResult result;
  std::vector<std::unique_ptr<Live>> live;          // per camera
  std::vector<std::vector<capture::Frame>> stamps;  // per camera: seq and timestamps only, for the frame sets
  std::atomic<bool> stop_all{false};                // the session cannot be written on
};

// Opens every camera, each under its name (cam0, cam1, ... unless named), and lists them in the
// manifest; a camera that cannot be opened ends the recording before anything is created.
std::vector<CaptureDevice> OpenCameras(const RecordOptions& options, capture::SessionManifest* manifest) {
  std::vector<CaptureDevice> devices;
  manifest->created_by = options.created_by;
  for (size_t i = 0; i < options.devices.size(); ++i) {
    capture::V4L2CameraOptions o = options.camera;
    o.name = options.names.empty() ? "cam" + std::to_string(i) : options.names[i];
    devices.push_back(OpenCaptureDevice(options.devices[i], o));
    manifest->cameras.push_back({devices.back().camera->cameras().front(), ""});
  }
  if (!options.rig_file.empty()) manifest->rig = "rig.yaml";
  if (!options.markers_file.empty()) manifest->markers = "markers.yaml";
  return devices;
}

// The rig and marker set copied into the session under the names its manifest gives them.
void CopySolveFiles(const RecordOptions& options, const capture::SessionManifest& manifest) {
  for (const auto& [from, to] : {std::pair{options.rig_file, manifest.rig}, {options.markers_file, manifest.markers}})
    if (!from.empty()) fs::copy_file(from, fs::path(options.out) / to, fs::copy_options::overwrite_existing);
}

// Camera c's thread: every frame it delivers appended to the session as it came, until the camera
// stops, the duration is over (on the frames' host clock) or the session cannot be written on.
void RecordCamera(const RecordOptions& options, size_t c, capture::SessionWriter& writer, Recording* r) {
  capture::V4L2Camera& camera = *r->devices[c].camera;
  CameraRecording& rec = r->result.cameras[c];
  Live& live = *r->live[c];
  const double cpu0 = util::ThreadCpuSeconds();
  const double system0 = ThreadSystemSeconds();
  int64_t first_host = -1;
  while (std::optional<capture::Frame> frame = camera.Next()) {
    if (first_host < 0) first_host = frame->host_t_ns;
    if (options.duration_s > 0 && frame->host_t_ns - first_host >= std::llround(options.duration_s * 1e9)) break;
    if (!writer.Append(static_cast<int>(c), *frame)) {
      r->stop_all = true;
      break;
    }
    ++rec.written;
    if (options.on_frame) options.on_frame(static_cast<int>(c), *frame);
    capture::Frame stamp;
    stamp.seq = frame->seq;
    stamp.t_ns = frame->t_ns;
    stamp.host_t_ns = frame->host_t_ns;
    r->stamps[c].push_back(std::move(stamp));
    std::lock_guard lock(live.mutex);
    live.recent.emplace_back(frame->t_ns, frame->host_t_ns);
    if (live.recent.size() > kRecentFrames) live.recent.pop_front();
  }
  rec.cpu_seconds = util::ThreadCpuSeconds() - cpu0;
  rec.system_seconds = ThreadSystemSeconds() - system0;
  std::lock_guard lock(live.mutex);
  live.running = false;
  live.error = camera.error();
}

// The status line: seconds recorded, each camera's rate, drops and skew, the data rate, and what
// the caller adds.
std::string StatusLine(const RecordOptions& options, double seconds, Recording& r) {
  std::deque<std::pair<int64_t, int64_t>> reference;
  int64_t reference_shift = 0;
  {
    std::lock_guard lock(r.live[0]->mutex);
    reference = r.live[0]->recent;
    std::vector<int64_t> d;
    for (auto& [t, host] : reference) d.push_back(host - t);
    reference_shift = Median(d);
  }
  std::string line = fmt::format("{:.1f} s", seconds);
  uint64_t bytes = 0;
  for (size_t c = 0; c < r.devices.size(); ++c) {
    const capture::V4L2CameraStats s = r.devices[c].camera->stats();
    bytes += s.bytes;
    line += "  " + CameraStatus(r.manifest.cameras[c].info.name, *r.live[c], s, reference, reference_shift, c == 0);
  }
  line += fmt::format("  {:.1f} MB/s", seconds > 0 ? 1e-6 * static_cast<double>(bytes) / seconds : 0.0);
  if (options.status) line += "  " + options.status();
  return line;
}

// The calling thread, ten times a second until every camera has stopped: the caller's tick, a stop
// request passed on to every camera, and the status line.
void WatchUntilStopped(const RecordOptions& options, std::chrono::steady_clock::time_point start, Recording* r) {
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (options.on_tick) options.on_tick();
    const bool stop = r->stop_all || (options.stop && *options.stop);
    if (stop)
      for (CaptureDevice& d : r->devices) d.camera->Stop();
    bool any = false;
    for (auto& l : r->live) {
      std::lock_guard lock(l->mutex);
      any = any || l->running;
    }
    if (!any) return;
    if (!options.observer.shows_status()) continue;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    options.observer.Status("rec", StatusLine(options, seconds, *r));
  }
}

// Each camera's counts, and the recorded frames grouped into frame sets (each camera's clock moved
// onto the host's by the median of host - device), within half a frame.
void Summarise(const RecordOptions& options, Recording* r) {
  const size_t n = r->devices.size();
  RecordResult& result = r->result;
  capture::ClockAlignment clocks(static_cast<int>(n));
  for (size_t c = 0; c < n; ++c)
    for (const capture::Frame& f : r->stamps[c]) clocks.Add(static_cast<int>(c), f);
  result.clock_shift_ns = clocks.Shifts();
  std::vector<std::vector<std::pair<int64_t, int64_t>>> times(n);
  double fps = 0;
  for (size_t c = 0; c < n; ++c) {
    CameraRecording& rec = result.cameras[c];
    const CaptureDevice& device = r->devices[c];
    rec.name = r->manifest.cameras[c].info.name;
    rec.device = options.devices[c];
    rec.granted = device.camera->granted();
    rec.stats = device.camera->stats();
    rec.error = device.camera->error();
    if (device.fake) {
      rec.fake = device.fake->stats();
      rec.cpu_seconds -= rec.fake->driver_cpu_seconds;
    }
    result.bytes += rec.stats.bytes;
    fps = std::max(fps, rec.granted.fps);
    for (const capture::Frame& f : r->stamps[c])
      times[c].emplace_back(f.t_ns + result.clock_shift_ns[c], static_cast<int64_t>(f.seq));
  }
  capture::GroupFramesByTime(times, capture::HalfFramePeriodNs(fps > 0 ? fps : 30), &result.sync);
}

// capture.json beside session.json: what each camera was asked and granted, its counts, its error,
// the frame sets' skew. A log: the session itself is complete without it.
void WriteCaptureLog(const RecordOptions& options, RecordResult* result) {
  nlohmann::json log = {{"created_by", options.created_by},
                        {"seconds", result->seconds},
                        {"writer_error", result->writer_error},
                        {"frame_sets", result->sync.sets},
                        {"complete_frame_sets", result->sync.complete},
                        {"mean_skew_ms", 1e-6 * result->sync.mean_skew_ns},
                        {"max_skew_ms", 1e-6 * static_cast<double>(result->sync.max_skew_ns)},
                        {"clock_shift_ns", result->clock_shift_ns},
                        {"cameras", nlohmann::json::array()}};
  for (const CameraRecording& c : result->cameras) log["cameras"].push_back(ToJson(c));
  try {
    util::WriteTextFileAtomically(options.out + "/capture.json", log.dump(2) + "\n");
  } catch (const std::exception& e) {
    if (result->writer_error.empty()) result->writer_error = e.what();
  }
}

}  // namespace

void RecordOptions::Check() const {
  // The command line's words: `hanimcap record` passes its arguments through unchecked.
  if (devices.empty()) throw std::invalid_argument("record: no camera named");
  if (!names.empty() && names.size() != devices.size())
    throw std::invalid_argument(
        fmt::format("record: {} names for {} cameras; give one per camera or none", names.size(), devices.size()));
  util::CheckOption(!out.empty(), "RecordOptions::out", out, "name the session folder to create");
  util::CheckOption(duration_s >= 0, "RecordOptions::duration_s", duration_s, "must be 0 (until stopped) or more");
}

bool RecordResult::ok() const {
  if (!writer_error.empty()) return false;
  return std::all_of(cameras.begin(), cameras.end(), [](const CameraRecording& c) { return c.error.empty(); });
}

RecordResult RecordSession(const RecordOptions& options) {
  options.Check();
  Recording r;
  r.devices = OpenCameras(options, &r.manifest);
  capture::SessionWriter writer(options.out, r.manifest);
  CopySolveFiles(options, r.manifest);
  if (options.on_open) {
    std::vector<capture::CameraInfo> cameras;
    for (const capture::SessionCamera& c : r.manifest.cameras) cameras.push_back(c.info);
    options.on_open(cameras);
  }
  r.result.cameras.resize(r.devices.size());
  r.stamps.resize(r.devices.size());
  for (size_t c = 0; c < r.devices.size(); ++c) r.live.push_back(std::make_unique<Live>());
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (size_t c = 0; c < r.devices.size(); ++c) threads.emplace_back([&, c] { RecordCamera(options, c, writer, &r); });
  WatchUntilStopped(options, start, &r);
  for (std::thread& t : threads) t.join();
  options.observer.End("rec");
  writer.Close();
  r.result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!writer.ok()) r.result.writer_error = writer.error();
  Summarise(options, &r);
  WriteCaptureLog(options, &r.result);
  return std::move(r.result);
}

}  // namespace hanimcap::pipeline
