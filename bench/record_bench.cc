#include "bench/record_bench.h"

#include <time.h>
#include <unistd.h>

#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/session_reader.h"
#include "pipeline/record_session.h"
#include "util/cpu_time.h"
#include "util/version.h"

namespace hanimcap::bench {
namespace {

namespace fs = std::filesystem;

std::string FakeName(const std::string& content, int camera, const std::vector<std::string>& session_cameras) {
  if (content == "pattern") return "fake:pattern,clock=real";
  const size_t at = content.rfind('@');
  const std::string session = at == std::string::npos ? content : content.substr(0, at);
  const std::string name =
      at == std::string::npos ? session_cameras[camera % session_cameras.size()] : content.substr(at + 1);
  return "fake:" + session + "@" + name + ",clock=real";
}

// The OpenCV peer: decode each recorded JPEG and encode it again as the MJPEG writer does.
RecordBenchResult OpenCvPeer(const std::string& session, const RecordBenchOptions& options, const fs::path& dir) {
  capture::SessionReader reader(session, {.verify_payloads = false, .decode = false});
  RecordBenchResult r;
  r.method = "opencv-decode-encode";
  r.cameras = 1;
  r.width = options.width;
  r.height = options.height;
  r.fps = options.fps;
  const fs::path file = dir / "opencv_peer.avi";
  cv::VideoWriter writer(file.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), options.fps,
                         cv::Size(reader.cameras()[0].width, reader.cameras()[0].height), false);
  if (!writer.isOpened())
    throw std::runtime_error("bench record: OpenCV's MJPEG writer would not open " + file.string());
  const size_t n = std::min<size_t>(reader.num_frames(0), static_cast<size_t>(options.peer_frames));
  double cpu = 0, bytes = 0;
  for (size_t i = 0; i < n; ++i) {
    const capture::Frame f = reader.ReadFrame(0, i, false);
    const double t0 = util::ThreadCpuSeconds();
    const cv::Mat gray = cv::imdecode(f.data, cv::IMREAD_GRAYSCALE);
    writer.write(gray);
    cpu += util::ThreadCpuSeconds() - t0;
    bytes += static_cast<double>(f.data.size());
  }
  writer.release();
  r.frames = static_cast<long long>(n);
  r.cpu_ms_per_frame = n > 0 ? 1e3 * cpu / static_cast<double>(n) : 0;
  r.jpeg_kb = n > 0 ? bytes / static_cast<double>(n) / 1024 : 0;
  return r;
}

}  // namespace

std::vector<RecordBenchResult> RunRecordBench(const RecordBenchOptions& options) {
  std::vector<std::string> session_cameras;
  if (options.content != "pattern") {
    const std::string session = options.content.substr(0, options.content.rfind('@'));
    capture::SessionReader reader(session, {.verify_payloads = false, .decode = false});
    for (const capture::CameraInfo& c : reader.cameras()) session_cameras.push_back(c.name);
  }
  const bool temporary = options.work.empty();
  const fs::path dir = temporary ? fs::temp_directory_path() / ("hanimcap_bench_record_" + std::to_string(getpid()))
                                 : fs::path(options.work);
  fs::remove_all(dir / "session");
  fs::create_directories(dir);

  pipeline::RecordOptions o;
  for (int c = 0; c < options.cameras; ++c) o.devices.push_back(FakeName(options.content, c, session_cameras));
  o.out = (dir / "session").string();
  o.camera.width = options.width;
  o.camera.height = options.height;
  o.camera.fps = options.fps;
  o.duration_s = options.seconds;
  o.observer = options.observer;
  o.created_by = util::CreatedBy("bench record");
  const pipeline::RecordResult recorded = pipeline::RecordSession(o);
  if (!recorded.ok()) {
    std::string why = recorded.writer_error;
    for (const pipeline::CameraRecording& c : recorded.cameras)
      if (!c.error.empty()) why += (why.empty() ? "" : "; ") + c.error;
    throw std::runtime_error("bench record: the recording failed: " + why);
  }

  RecordBenchResult ours;
  ours.method = "hanimcap-record";
  ours.cameras = options.cameras;
  ours.width = recorded.cameras[0].granted.width;
  ours.height = recorded.cameras[0].granted.height;
  ours.fps = recorded.cameras[0].granted.fps;
  ours.seconds = recorded.seconds;
  double cpu = 0, system = 0, driver_cpu = 0;
  for (const pipeline::CameraRecording& c : recorded.cameras) {
    ours.frames += static_cast<long long>(c.written);
    ours.dropped_by_us += c.fake ? static_cast<long long>(c.fake->dropped_no_buffer) : 0;
    ours.dropped_seen += static_cast<long long>(c.stats.dropped);
    cpu += c.cpu_seconds;
    system += c.system_seconds;
    driver_cpu += c.fake ? c.fake->driver_cpu_seconds : 0;
  }
  ours.system_ms_per_frame = ours.frames > 0 ? 1e3 * system / static_cast<double>(ours.frames) : 0;
  ours.driver_cpu_ms_per_frame = ours.frames > 0 ? 1e3 * driver_cpu / static_cast<double>(ours.frames) : 0;
  ours.cpu_ms_per_frame = ours.frames > 0 ? 1e3 * cpu / static_cast<double>(ours.frames) : 0;
  ours.jpeg_kb = ours.frames > 0 ? static_cast<double>(recorded.bytes) / static_cast<double>(ours.frames) / 1024 : 0;
  ours.mb_per_s = recorded.seconds > 0 ? 1e-6 * static_cast<double>(recorded.bytes) / recorded.seconds : 0;
  std::vector<RecordBenchResult> results = {ours, OpenCvPeer(o.out, options, dir)};
  if (temporary) fs::remove_all(dir);
  return results;
}

std::string RecordResultJson(const RecordBenchResult& r) {
  return nlohmann::json{{"bench", "record"},
                        {"method", r.method},
                        {"cameras", r.cameras},
                        {"width", r.width},
                        {"height", r.height},
                        {"fps", r.fps},
                        {"seconds", r.seconds},
                        {"frames", r.frames},
                        {"dropped_by_us", r.dropped_by_us},
                        {"dropped_seen", r.dropped_seen},
                        {"cpu_ms_per_frame", r.cpu_ms_per_frame},
                        {"system_ms_per_frame", r.system_ms_per_frame},
                        {"fake_driver_cpu_ms_per_frame", r.driver_cpu_ms_per_frame},
                        {"jpeg_kb", r.jpeg_kb},
                        {"mb_per_s", r.mb_per_s}}
      .dump();
}

std::string RecordResultTable(const std::vector<RecordBenchResult>& results) {
  std::string t = fmt::format("{:<22} {:>7} {:>9} {:>7} {:>10} {:>9} {:>9} {:>8} {:>7}\n", "method", "cameras", "size",
                              "frames", "dropped", "CPU ms/f", "kernel", "kB/frame", "MB/s");
  for (const RecordBenchResult& r : results)
    t += fmt::format("{:<22} {:>7} {:>9} {:>7} {:>10} {:>9.4f} {:>9.4f} {:>8.1f} {:>7.1f}\n", r.method, r.cameras,
                     fmt::format("{}x{}", r.width, r.height), r.frames,
                     r.method == "hanimcap-record" ? std::to_string(r.dropped_by_us) : "-", r.cpu_ms_per_frame,
                     r.system_ms_per_frame, r.jpeg_kb, r.mb_per_s);
  if (results.size() == 2 && results[0].cpu_ms_per_frame > 0)
    t += fmt::format("OpenCV's decode + encode costs {:.0f}x our record path per frame\n",
                     results[1].cpu_ms_per_frame / results[0].cpu_ms_per_frame);
  return t;
}

}  // namespace hanimcap::bench
