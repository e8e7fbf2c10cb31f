// What fake cameras show: the generated test pattern (every frame stamped with its sequence
// number), or the frames of one camera of a recorded session, looped; and the configurations that
// go with them (a typical USB webcam, a recorded camera).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "capture/fake_uvc_config.h"

namespace hanimcap::capture {

// The frames of a fake without FakeUvcConfig::content: a still image (a checkerboard over a
// horizontal ramp) in the format's layout, made once per format and size, and on each frame its
// sequence number (MJPEG: "hanimcap fake seq=N" in a COM segment after SOI; raw: the first 8
// bytes, little-endian), so that every frame differs.
class FakeTestPattern {
 public:
  std::vector<uint8_t> FrameBytes(uint32_t fourcc, int width, int height, uint64_t seq);

 private:
  std::map<std::tuple<uint32_t, int, int>, std::vector<uint8_t>> stills_;
};

// A typical 720p USB webcam: MJPEG 1920x1080, 1280x720, 640x480 at 30/15 fps (60 fps at 640x480),
// YUYV 640x480 at 30 fps and 1280x720 at 10 fps (USB 2 bandwidth), the UVC exposure controls
// (auto exposure menu, exposure_time_absolute 3-2047 in 100 us units, exposure dynamic framerate),
// gain 0-255, focus_automatic_continuous, white_balance_automatic, brightness.
FakeUvcConfig DefaultFakeConfig();

// A fake camera that plays back one camera of a recorded session: the session's format (MJPEG, or
// GREY for a gray session) at its size and nominal rate (rounded to whole fps) only, frames in file
// order and looped (all read into memory now). Throws SessionError for a session that cannot
// be read, std::invalid_argument for an unknown camera (naming the ones there are).
FakeUvcConfig FakeConfigFromSession(const std::string& session, const std::string& camera);

}  // namespace hanimcap::capture
