// Where frames come from: V4L2 cameras, video files, recorded sessions. The one interface of the
// capture module, because these really are several implementations of the same thing.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "capture/frame.h"

namespace hanimcap::capture {

enum class PixelFormat {
  kMjpeg,  // each frame one JPEG image (V4L2 fourcc MJPG)
  kGray8,  // width*height bytes, row-major, no padding (V4L2 fourcc GREY)
};

// The V4L2 fourcc name ("MJPG", "GREY"), used in session.json.
const char* PixelFormatName(PixelFormat format);
// The inverse of PixelFormatName; nullopt for anything else.
std::optional<PixelFormat> ParsePixelFormat(const std::string& name);

struct CameraInfo {
  std::string name;  // unique within a source, e.g. "cam0"
  int width = 0;     // pixels
  int height = 0;
  double fps = 0;  // nominal frame rate the camera was set to
  PixelFormat format = PixelFormat::kMjpeg;
  std::string device;  // e.g. "/dev/video0", a file path, or "synthetic"; may be empty
};

class FrameSource {
 public:
  virtual ~FrameSource();
  virtual const std::vector<CameraInfo>& cameras() const = 0;
  // The next frame of any camera (in device-timestamp order where the source can tell), or nullopt
  // at the end.
  virtual std::optional<Frame> Next() = 0;
};

}  // namespace hanimcap::capture
