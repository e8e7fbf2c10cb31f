#include "capture/frame_source.h"

namespace hanimcap::capture {

FrameSource::~FrameSource() = default;

const char* PixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMjpeg:
      return "MJPG";
    case PixelFormat::kGray8:
      return "GREY";
  }
  return "?";
}

std::optional<PixelFormat> ParsePixelFormat(const std::string& name) {
  if (name == "MJPG") return PixelFormat::kMjpeg;
  if (name == "GREY") return PixelFormat::kGray8;
  return std::nullopt;
}

}  // namespace hanimcap::capture
