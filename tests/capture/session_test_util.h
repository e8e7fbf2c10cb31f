// Shared by the capture tests: temporary folders and sessions with known, deterministic frames.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include "tests/test_util.h"

#include "capture/frame.h"
#include "capture/session_format.h"
#include "capture/session_writer.h"

namespace hanimcap::capture::testing {

namespace fs = std::filesystem;

// A fresh folder per test, removed afterwards.
using test_util::TempDirTest;

inline SessionCamera Camera(const std::string& name, int width, int height, PixelFormat format, double fps = 30) {
  SessionCamera c;
  c.info.name = name;
  c.info.width = width;
  c.info.height = height;
  c.info.fps = fps;
  c.info.format = format;
  c.info.device = "synthetic";
  return c;
}

inline SessionManifest Manifest(std::vector<SessionCamera> cameras) {
  SessionManifest m;
  m.created_by = "hanimcap capture tests";
  m.created = "2024-01-01T00:00:00Z";  // fixed, so that two writes give the same bytes
  m.cameras = std::move(cameras);
  return m;
}

// A gray image that differs per camera and seq in every pixel, with edges and gradients a JPEG
// has to work for.
inline cv::Mat Pattern(int camera, uint64_t seq, int width, int height) {
  cv::Mat img(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      img.at<uint8_t>(y, x) =
          uint8_t((x * 3 + y * 7 + int(seq) * 11 + camera * 101 + ((x / 8 + y / 8) % 2) * 60) & 0xff);
  return img;
}

// Device time of a test camera's frame `seq`: a 30 fps clock, each camera offset by a fraction
// of a frame so that merging by time is testable.
inline int64_t FrameTime(int camera, uint64_t seq) {
  return 1'000'000'000 + int64_t(seq) * 33'333'333 + camera * 5'000'000;
}

// The frame a test camera sends at `seq`: raw gray rows or JPEG bytes made with OpenCV.
inline Frame MakeFrame(int camera, uint64_t seq, const CameraInfo& info) {
  Frame f;
  f.camera = camera;
  f.seq = seq;
  f.t_ns = FrameTime(camera, seq);
  f.host_t_ns = f.t_ns + 2'000'000 + int64_t(seq % 3) * 100'000;
  f.flags = kFlagKeyframe | (seq % 7 == 3 ? kFlagError : 0u);
  const cv::Mat img = Pattern(camera, seq, info.width, info.height);
  if (info.format == PixelFormat::kGray8) {
    f.data.assign(img.data, img.data + img.total());
  } else {
    cv::imencode(".jpg", img, f.data, {cv::IMWRITE_JPEG_QUALITY, 90});
  }
  return f;
}

// Writes `frames` frames per camera, seq 0.. in order, and closes.
inline void WriteSession(const fs::path& folder, const SessionManifest& manifest, int frames) {
  SessionWriter writer(folder.string(), manifest);
  for (int seq = 0; seq < frames; ++seq)
    for (size_t c = 0; c < manifest.cameras.size(); ++c)
      ASSERT_TRUE(writer.Append(int(c), MakeFrame(int(c), uint64_t(seq), manifest.cameras[c].info))) << writer.error();
  ASSERT_TRUE(writer.Close()) << writer.error();
}

inline std::vector<uint8_t> ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void WriteBytes(const fs::path& p, const std::vector<uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

inline double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return 1e9;
  double max = 0;
  cv::Mat d;
  cv::absdiff(a, b, d);
  cv::minMaxLoc(d, nullptr, &max);
  return max;
}

}  // namespace hanimcap::capture::testing
