// Frame bytes to an 8-bit grayscale image: JPEG through libjpeg-turbo straight to gray (TJPF_GRAY,
// about a third cheaper than decoding colour), raw gray copied through.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

#include "capture/frame_source.h"

namespace hanimcap::capture {

class GrayDecoder {
 public:
  GrayDecoder() = default;
  ~GrayDecoder();
  GrayDecoder(const GrayDecoder&) = delete;
  GrayDecoder& operator=(const GrayDecoder&) = delete;

  // Decodes `size` bytes of `format` that should be a width x height image into *gray (CV_8UC1).
  // Returns false with *error saying why for anything short of a clean decode of the expected
  // size: a truncated or corrupt JPEG (libjpeg warnings count: a half-decoded webcam frame would
  // give wrong tag corners), another image size, too few bytes.
  bool Decode(const uint8_t* data, size_t size, PixelFormat format, int width, int height, cv::Mat* gray,
              std::string* error);

 private:
  // Drops the decompressor after a failure: a libturbojpeg 2.1 handle can keep state from a
  // corrupt image that makes the next good one fail (seen in the tests: "Bogus Huffman table
  // definition" for a good JPEG), so each failure costs a fresh handle instead.
  void Reset();

  void* handle_ = nullptr;  // tjhandle, created on first use
};

}  // namespace hanimcap::capture
