#include "capture/video_file_source.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <set>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "capture/fourcc.h"
#include "capture/gray_decoder.h"
#include "capture/gray_encoder.h"
#include "util/option_check.h"

namespace hanimcap::capture {
namespace {

namespace fs = std::filesystem;

// Frames read ahead at opening: enough intervals for a median that one late frame does not move.
constexpr size_t kReadAhead = 9;

bool WholeJpeg(const std::vector<uint8_t>& b) {
  return b.size() >= 4 && b[0] == 0xFF && b[1] == 0xD8 && b[b.size() - 2] == 0xFF && b[b.size() - 1] == 0xD9;
}

std::string WhatToDo(const std::string& path) {
  return "check that it plays (ffprobe " + path + "), or convert it: ffmpeg -i " + path + " -c:v mjpeg -q:v 2 OUT.avi";
}

cv::VideoCapture Open(const std::string& path, bool raw) {
  cv::VideoCapture cap;
  // The raw mode (OpenCV 4.6's FFmpeg backend, CAP_PROP_FORMAT -1 at opening) hands out each packet
  // as the demuxer read it: for MJPEG in AVI or Matroska one whole JPEG, SOI to EOI.
  if (raw ? cap.open(path, cv::CAP_FFMPEG, {cv::CAP_PROP_FORMAT, -1}) : cap.open(path, cv::CAP_FFMPEG)) return cap;
  throw std::runtime_error("cannot read " + path +
                           " as a video: OpenCV's FFmpeg backend finds no video stream in it that it can decode; " +
                           WhatToDo(path));
}

// The stream's JPEG packets can be the payloads when the first is a JPEG that decodes to the frame
// the decoder gives (same size; no rotation from the container's metadata, which the decoder
// applies and a packet does not carry).
bool CanPassThrough(const std::string& path, const cv::Mat& first_decoded, double orientation) {
  if (orientation != 0) return false;
  cv::VideoCapture raw = Open(path, true);
  cv::Mat packet;
  if (!raw.read(packet) || packet.empty()) return false;
  const std::vector<uint8_t> bytes(packet.data, packet.data + packet.total() * packet.elemSize());
  if (!WholeJpeg(bytes)) return false;
  GrayDecoder decoder;
  cv::Mat gray;
  std::string error;
  return decoder.Decode(bytes.data(), bytes.size(), PixelFormat::kMjpeg, first_decoded.cols, first_decoded.rows, &gray,
                        &error);
}

}  // namespace

struct VideoFileSource::Stream {
  std::string path;
  int camera = 0;
  int width = 0, height = 0;
  // The timestamps always, and the frames unless passing through: in the raw mode OpenCV 4.6
  // reports no timestamps (CAP_PROP_POS_MSEC stays 0; measured), so a pass-through decodes twice,
  // once here for the time only (a few ms a frame).
  cv::VideoCapture decoded;
  cv::VideoCapture raw;  // pass-through: the JPEG packets, in step with `decoded`
  VideoFileStats stats;
  uint64_t estimated = 0;
  int64_t offset_ns = 0;
  int64_t frame_ns = 0;     // 1 / fps, for frames without a timestamp
  int64_t last_t_ns = 0;    // the container's time of the frame before (offset not added)
  std::deque<Frame> ahead;  // read, not yet handed out
  bool ended = false;
  GrayEncoder encoder;
  GrayDecoder decoder;

  // The file's next frame, or nullopt at its end.
  std::optional<Frame> Read(int jpeg_quality, bool decode) {
    if (ended) return std::nullopt;
    cv::Mat packet;
    if (!decoded.grab()) {
      ended = true;
      if (stats.passthrough && raw.grab())
        throw std::runtime_error(path + ": the decoder ended after " + std::to_string(stats.frames) +
                                 " frames but the file has more JPEG packets; " + WhatToDo(path));
      return std::nullopt;
    }
    Frame f;
    f.camera = camera;
    f.seq = stats.frames;
    f.flags = kFlagKeyframe;
    // CAP_PROP_POS_MSEC (OpenCV 4.6, FFmpeg backend) is the presentation time of the frame just
    // grabbed, relative to the stream's start time: 0 for the first frame; i/fps, exact to the
    // double, for a constant-rate AVI or MP4; the container's own times for a variable-rate file
    // (a Matroska file: whole milliseconds, its time base). Measured on this machine. It reads 0 for
    // a frame without one (the last frames of an H.264 stream with B-frames, flushed from the
    // decoder after the last packet): those get 1/fps after the frame before.
    int64_t t = std::llround(decoded.get(cv::CAP_PROP_POS_MSEC) * 1e6);
    if (stats.frames > 0 && t <= last_t_ns) {
      t = last_t_ns + frame_ns;
      ++stats.extrapolated;
    }
    last_t_ns = t;
    f.t_ns = t + offset_ns;
    f.host_t_ns = 0;

    if (stats.passthrough) {
      if (!raw.read(packet) || packet.empty())
        throw std::runtime_error(path + ": the decoder gave frame " + std::to_string(stats.frames) +
                                 " but the file has no JPEG packet for it; " + WhatToDo(path));
      f.data.assign(packet.data, packet.data + packet.total() * packet.elemSize());
      if (!WholeJpeg(f.data)) f.flags |= kFlagTruncatedJpeg;
    } else {
      cv::Mat image, gray;
      if (!decoded.retrieve(image) || image.empty())
        throw std::runtime_error(path + ": frame " + std::to_string(stats.frames) + " does not decode; " +
                                 WhatToDo(path));
      if (image.channels() == 1) {
        gray = image;
      } else {
        cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
      }
      if (gray.cols != width || gray.rows != height)
        throw std::runtime_error(path + ": frame " + std::to_string(stats.frames) + " is " + std::to_string(gray.cols) +
                                 "x" + std::to_string(gray.rows) + ", the first was " + std::to_string(width) + "x" +
                                 std::to_string(height) + "; hanimcap needs one size per camera: " + WhatToDo(path));
      f.data = encoder.Encode(gray.data, gray.cols, gray.rows, static_cast<int>(gray.step), jpeg_quality);
    }
    if (decode) {
      std::string error;
      if (!decoder.Decode(f.data.data(), f.data.size(), PixelFormat::kMjpeg, width, height, &f.gray, &error))
        f.flags |= kFlagDecodeError;
    }
    ++stats.frames;
    return f;
  }
};

void VideoFileSourceOptions::Check() const {
  util::CheckOption(jpeg_quality >= 1 && jpeg_quality <= 100, "VideoFileSourceOptions::jpeg_quality", jpeg_quality,
                    "must be 1-100");
}

VideoFileSource::VideoFileSource(const std::vector<VideoFile>& files, VideoFileSourceOptions options)
    : options_(options) {
  options.Check();
  if (files.empty()) throw std::invalid_argument("VideoFileSource: no video files");
  std::set<std::string> names;
  for (size_t i = 0; i < files.size(); ++i) {
    const VideoFile& file = files[i];
    auto s = std::make_unique<Stream>();
    s->path = file.path;
    s->camera = static_cast<int>(i);
    std::error_code ec;
    if (!fs::exists(file.path, ec)) throw std::runtime_error("video file " + file.path + " not found");
    if (fs::is_directory(file.path, ec)) throw std::runtime_error(file.path + " is a folder, not a video file");
    if (!std::isfinite(file.offset_s))
      throw std::invalid_argument(file.path + ": the time offset must be a finite number of seconds");
    s->offset_ns = std::llround(file.offset_s * 1e9);

    s->decoded = Open(file.path, false);
    s->stats.codec = OpenCvFourccName(s->decoded.get(cv::CAP_PROP_FOURCC));
    s->stats.fps_reported = s->decoded.get(cv::CAP_PROP_FPS);
    const double count = s->decoded.get(cv::CAP_PROP_FRAME_COUNT);
    s->estimated = std::isfinite(count) && count > 0 ? static_cast<uint64_t>(count) : 0;
    const bool fps_known = std::isfinite(s->stats.fps_reported) && s->stats.fps_reported > 0;
    s->frame_ns = fps_known ? std::llround(1e9 / s->stats.fps_reported) : 33'333'333;

    // The first frame, decoded, gives the size (after any rotation the container asks for) and
    // decides whether the packets can pass through; then the file is read again from its start.
    cv::Mat first;
    if (!s->decoded.read(first) || first.empty())
      throw std::runtime_error(file.path + " has no video frames that OpenCV's FFmpeg backend can decode; " +
                               WhatToDo(file.path));
    s->width = first.cols;
    s->height = first.rows;
    s->stats.passthrough = CanPassThrough(file.path, first, s->decoded.get(cv::CAP_PROP_ORIENTATION_META));
    s->decoded = Open(file.path, false);
    if (s->stats.passthrough) s->raw = Open(file.path, true);

    while (s->ahead.size() < kReadAhead) {
      std::optional<Frame> f = s->Read(options_.jpeg_quality, options_.decode);
      if (!f) break;
      s->ahead.push_back(std::move(*f));
    }
    // CAP_PROP_FPS is FFmpeg's guess from the container: the nominal rate for a constant-rate file,
    // but for a variable-rate one it can be anything (a Matroska file: 1000, its time base). The
    // first frames' median interval decides: the reported rate when within 10 % of it, else its own.
    std::vector<int64_t> intervals;
    for (size_t k = 1; k < s->ahead.size(); ++k) intervals.push_back(s->ahead[k].t_ns - s->ahead[k - 1].t_ns);
    double fps = s->stats.fps_reported;
    if (!intervals.empty()) {
      std::nth_element(intervals.begin(), intervals.begin() + long(intervals.size() / 2), intervals.end());
      const double median = static_cast<double>(intervals[intervals.size() / 2]);
      if (!fps_known || std::abs(1e9 / fps - median) > 0.1 * median) fps = 1e9 / median;
    } else if (!fps_known) {
      throw std::runtime_error(file.path + " has a single frame and no frame rate; " + WhatToDo(file.path));
    }
    s->frame_ns = std::llround(1e9 / fps);

    CameraInfo info;
    info.name = file.name.empty() ? "cam" + std::to_string(i) : file.name;
    if (!names.insert(info.name).second)
      throw std::invalid_argument("two video files are named " + info.name + "; camera names must be unique");
    info.width = s->width;
    info.height = s->height;
    info.fps = fps;
    info.format = PixelFormat::kMjpeg;
    info.device = file.path;
    cameras_.push_back(info);
    streams_.push_back(std::move(s));
  }
}

VideoFileSource::~VideoFileSource() = default;

std::optional<Frame> VideoFileSource::Next() {
  Stream* best = nullptr;
  for (const auto& s : streams_) {
    if (s->ahead.empty()) {
      std::optional<Frame> f = s->Read(options_.jpeg_quality, options_.decode);
      if (!f) continue;
      s->ahead.push_back(std::move(*f));
    }
    if (!best || s->ahead.front().t_ns < best->ahead.front().t_ns) best = s.get();
  }
  if (!best) return std::nullopt;
  Frame f = std::move(best->ahead.front());
  best->ahead.pop_front();
  return f;
}

const VideoFileStats& VideoFileSource::stats(int camera) const { return streams_.at(camera)->stats; }

uint64_t VideoFileSource::estimated_frames(int camera) const { return streams_.at(camera)->estimated; }

}  // namespace hanimcap::capture
