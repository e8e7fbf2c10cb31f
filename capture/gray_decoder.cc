#include "capture/gray_decoder.h"

#include <cstring>

#include <turbojpeg.h>

namespace hanimcap::capture {

GrayDecoder::~GrayDecoder() { Reset(); }

void GrayDecoder::Reset() {
  if (handle_) tjDestroy(static_cast<tjhandle>(handle_));
  handle_ = nullptr;
}

bool GrayDecoder::Decode(const uint8_t* data, size_t size, PixelFormat format, int width, int height, cv::Mat* gray,
                         std::string* error) {
  *gray = cv::Mat();
  if (format == PixelFormat::kGray8) {
    const size_t expected = size_t(width) * size_t(height);
    if (size != expected) {
      *error = "raw gray frame has " + std::to_string(size) + " bytes, expected " + std::to_string(expected) + " for " +
               std::to_string(width) + "x" + std::to_string(height);
      return false;
    }
    gray->create(height, width, CV_8UC1);
    std::memcpy(gray->data, data, size);
    return true;
  }

  if (size < 4 || data[0] != 0xFF || data[1] != 0xD8) {
    *error = "not a JPEG (no SOI marker)";
    return false;
  }
  if (!handle_) handle_ = tjInitDecompress();
  if (!handle_) {
    *error = std::string("cannot start the JPEG decoder: ") + tjGetErrorStr2(nullptr);
    return false;
  }
  auto* tj = static_cast<tjhandle>(handle_);
  int w = 0, h = 0, subsamp = 0, colorspace = 0;
  // libturbojpeg 2.1 takes a non-const buffer but does not write to it.
  auto* buf = const_cast<unsigned char*>(data);
  if (tjDecompressHeader3(tj, buf, static_cast<unsigned long>(size), &w, &h, &subsamp, &colorspace) != 0) {
    *error = std::string("JPEG header: ") + tjGetErrorStr2(tj);
    Reset();
    return false;
  }
  if (w != width || h != height) {
    *error = "JPEG is " + std::to_string(w) + "x" + std::to_string(h) + ", the camera's size is " +
             std::to_string(width) + "x" + std::to_string(height);
    return false;
  }
  cv::Mat out(h, w, CV_8UC1);
  // LIMITSCANS: a corrupt progressive JPEG could otherwise take minutes (libjpeg-turbo's guard).
  if (tjDecompress2(tj, buf, static_cast<unsigned long>(size), out.data, w, static_cast<int>(out.step), h, TJPF_GRAY,
                    TJFLAG_LIMITSCANS) != 0) {
    const bool warning = tjGetErrorCode(tj) == TJERR_WARNING;
    *error = std::string("JPEG data") + (warning ? " (warning)" : "") + ": " + tjGetErrorStr2(tj);
    Reset();
    return false;
  }
  *gray = out;
  return true;
}

}  // namespace hanimcap::capture
