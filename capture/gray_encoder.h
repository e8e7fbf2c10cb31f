// 8-bit grayscale images to baseline JPEG (libjpeg-turbo), as an MJPEG webcam sends its frames:
// what the renderer writes, what `import` stores for videos of other codecs, and the fake UVC
// camera's test pattern.
#pragma once

#include <cstdint>
#include <vector>

namespace hanimcap::capture {

class GrayEncoder {
 public:
  GrayEncoder() = default;
  ~GrayEncoder();
  GrayEncoder(const GrayEncoder&) = delete;
  GrayEncoder& operator=(const GrayEncoder&) = delete;

  // A width x height image, rows `stride` bytes apart (0: width), at quality 1..100, with the
  // accurate integer DCT (the fast one costs edge precision, which is what tags need). Throws
  // std::invalid_argument for a bad quality, std::runtime_error with libjpeg-turbo's message.
  std::vector<uint8_t> Encode(const uint8_t* gray, int width, int height, int stride, int quality);

 private:
  void* handle_ = nullptr;  // tjhandle, created on first use and kept: a frame at a time
};

// One image with an encoder of its own.
std::vector<uint8_t> EncodeGrayJpeg(const uint8_t* gray, int width, int height, int quality);

}  // namespace hanimcap::capture
