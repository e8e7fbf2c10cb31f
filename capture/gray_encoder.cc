#include "capture/gray_encoder.h"

#include <stdexcept>
#include <string>

#include <turbojpeg.h>

namespace hanimcap::capture {

GrayEncoder::~GrayEncoder() {
  if (handle_) tjDestroy(handle_);
}

std::vector<uint8_t> GrayEncoder::Encode(const uint8_t* gray, int width, int height, int stride, int quality) {
  if (quality < 1 || quality > 100)
    throw std::invalid_argument("JPEG quality must be 1-100, got " + std::to_string(quality));
  if (!handle_) handle_ = tjInitCompress();
  if (!handle_) throw std::runtime_error(std::string("cannot start the JPEG encoder: ") + tjGetErrorStr2(nullptr));
  unsigned char* out = nullptr;
  unsigned long size = 0;
  if (tjCompress2(handle_, gray, width, stride, height, TJPF_GRAY, &out, &size, TJSAMP_GRAY, quality,
                  TJFLAG_ACCURATEDCT) != 0) {
    const std::string message = tjGetErrorStr2(handle_);
    tjFree(out);
    throw std::runtime_error("JPEG encoding failed: " + message);
  }
  std::vector<uint8_t> bytes(out, out + size);
  tjFree(out);
  return bytes;
}

std::vector<uint8_t> EncodeGrayJpeg(const uint8_t* gray, int width, int height, int quality) {
  GrayEncoder encoder;
  return encoder.Encode(gray, width, height, 0, quality);
}

}  // namespace hanimcap::capture
