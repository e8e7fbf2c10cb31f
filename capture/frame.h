// One image from one camera, as the camera delivered it, plus its grayscale decoding.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace hanimcap::capture {

// Frame::flags. Bits 0-15 describe what the camera (or the capture code) saw and are recorded in
// sessions; bits 16-31 are set by readers only and are never written to disk.
enum FrameFlag : uint32_t {
  kFlagError = 1u << 0,          // the driver flagged the buffer as broken (V4L2_BUF_FLAG_ERROR)
  kFlagKeyframe = 1u << 1,       // V4L2_BUF_FLAG_KEYFRAME (every MJPEG frame is one)
  kFlagTruncatedJpeg = 1u << 2,  // the capture code found no JPEG SOI or EOI marker
  kFlagSynthetic = 1u << 3,      // rendered, not seen by a camera
  kRecordedFlagsMask = 0xffffu,
  kFlagDecodeError = 1u << 16,  // reader: the payload is intact but would not decode to gray
  kFlagCrcError = 1u << 17,     // reader: the payload does not match its recorded checksum
};

struct Frame {
  int camera = 0;             // index into FrameSource::cameras()
  uint64_t seq = 0;           // the camera's sequence number; gaps mean dropped frames
  int64_t t_ns = 0;           // device timestamp (V4L2 buffers: CLOCK_MONOTONIC), nanoseconds
  int64_t host_t_ns = 0;      // host CLOCK_MONOTONIC when the frame was received
  uint32_t flags = 0;         // FrameFlag bits
  std::vector<uint8_t> data;  // bytes as the camera sent them: JPEG, or raw 8-bit gray rows
  cv::Mat gray;               // CV_8UC1 decoding of data; empty when not decoded or undecodable
};

}  // namespace hanimcap::capture
