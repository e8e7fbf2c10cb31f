#include "capture/fake_frame_content.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>

#include "capture/frame.h"
#include "capture/gray_encoder.h"
#include "capture/session_reader.h"

namespace hanimcap::capture {
namespace {

// The test pattern's still image in the format's layout.
std::vector<uint8_t> TestPattern(uint32_t fourcc, int width, int height) {
  std::vector<uint8_t> gray(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      gray[size_t(y) * width + x] = static_cast<uint8_t>(((x / 40 + y / 40) % 2 ? 150 : 40) + 60 * x / width);
  if (fourcc == V4L2_PIX_FMT_MJPEG) return EncodeGrayJpeg(gray.data(), width, height, 85);
  if (fourcc == V4L2_PIX_FMT_GREY) return gray;
  std::vector<uint8_t> yuyv(gray.size() * 2, 128);
  for (size_t i = 0; i < gray.size(); ++i) yuyv[2 * i] = gray[i];
  return yuyv;
}

// One of WebcamControls (step 1).
FakeControl Control(uint32_t id, const char* name, uint32_t type, int32_t min, int32_t max, int32_t def,
                    std::map<int32_t, std::string> menu = {}) {
  FakeControl c;
  c.id = id;
  c.name = name;
  c.type = type;
  c.minimum = min;
  c.maximum = max;
  c.default_value = def;
  c.menu = std::move(menu);
  return c;
}

// uvcvideo's names for the UVC controls motion capture cares about.
std::vector<FakeControl> WebcamControls() {
  return {
      Control(V4L2_CID_EXPOSURE_AUTO, "Auto Exposure", V4L2_CTRL_TYPE_MENU, 1, 3, V4L2_EXPOSURE_APERTURE_PRIORITY,
              {{V4L2_EXPOSURE_MANUAL, "Manual Mode"}, {V4L2_EXPOSURE_APERTURE_PRIORITY, "Aperture Priority Mode"}}),
      Control(V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure Time, Absolute", V4L2_CTRL_TYPE_INTEGER, 3, 2047, 156),
      Control(V4L2_CID_EXPOSURE_AUTO_PRIORITY, "Exposure, Dynamic Framerate", V4L2_CTRL_TYPE_BOOLEAN, 0, 1, 1),
      Control(V4L2_CID_GAIN, "Gain", V4L2_CTRL_TYPE_INTEGER, 0, 255, 0),
      Control(V4L2_CID_FOCUS_AUTO, "Focus, Automatic Continuous", V4L2_CTRL_TYPE_BOOLEAN, 0, 1, 1),
      Control(V4L2_CID_AUTO_WHITE_BALANCE, "White Balance, Automatic", V4L2_CTRL_TYPE_BOOLEAN, 0, 1, 1),
      Control(V4L2_CID_BRIGHTNESS, "Brightness", V4L2_CTRL_TYPE_INTEGER, -64, 64, 0),
  };
}

}  // namespace

std::vector<uint8_t> FakeTestPattern::FrameBytes(uint32_t fourcc, int width, int height, uint64_t seq) {
  auto key = std::make_tuple(fourcc, width, height);
  auto it = stills_.find(key);
  if (it == stills_.end()) it = stills_.emplace(key, TestPattern(fourcc, width, height)).first;
  std::vector<uint8_t> bytes = it->second;
  if (fourcc == V4L2_PIX_FMT_MJPEG) {
    // A COM segment right after SOI carries the sequence number, so each frame differs.
    const std::string text = "hanimcap fake seq=" + std::to_string(seq);
    const size_t len = text.size() + 2;
    std::vector<uint8_t> com = {0xFF, 0xFE, static_cast<uint8_t>(len >> 8), static_cast<uint8_t>(len & 0xff)};
    com.insert(com.end(), text.begin(), text.end());
    bytes.insert(bytes.begin() + 2, com.begin(), com.end());
  } else {
    for (int i = 0; i < 8 && i < int(bytes.size()); ++i) bytes[i] = static_cast<uint8_t>(seq >> (8 * i));
  }
  return bytes;
}

FakeUvcConfig DefaultFakeConfig() {
  FakeUvcConfig config;
  config.formats = {
      {V4L2_PIX_FMT_MJPEG, "Motion-JPEG", {{1920, 1080, {30, 15}}, {1280, 720, {30, 15}}, {640, 480, {60, 30, 15}}}},
      {V4L2_PIX_FMT_YUYV, "YUYV 4:2:2", {{640, 480, {30}}, {1280, 720, {10}}}},
  };
  config.controls = WebcamControls();
  return config;
}

FakeUvcConfig FakeConfigFromSession(const std::string& session, const std::string& camera) {
  SessionReaderOptions options;
  options.decode = false;
  SessionReader reader(session, options);
  const int cam = reader.FindCamera(camera);
  if (cam < 0) {
    std::string names;
    for (const CameraInfo& c : reader.cameras()) names += (names.empty() ? "" : ", ") + c.name;
    throw std::invalid_argument(session + ": no camera '" + camera + "' (the session has " +
                                (names.empty() ? std::string("none") : names) + ")");
  }
  const CameraInfo& info = reader.cameras()[cam];
  auto frames = std::make_shared<std::vector<std::vector<uint8_t>>>();
  for (size_t i = 0; i < reader.num_frames(cam); ++i) {
    Frame f = reader.ReadFrame(cam, i, false);
    if (!(f.flags & kFlagCrcError)) frames->push_back(std::move(f.data));
  }
  if (frames->empty()) throw SessionError(session + ": camera " + camera + " has no readable frames to play back");
  const int fps = std::max(1, static_cast<int>(std::lround(info.fps)));
  FakeUvcConfig config;
  config.card = "Fake UVC Camera (" + camera + ")";
  config.bus_info = "usb-fake-" + camera;
  if (info.format == PixelFormat::kMjpeg)
    config.formats = {{V4L2_PIX_FMT_MJPEG, "Motion-JPEG", {{info.width, info.height, {fps}}}}};
  else
    config.formats = {{V4L2_PIX_FMT_GREY, "8-bit Greyscale", {{info.width, info.height, {fps}}}}};
  config.controls = WebcamControls();
  config.content = [frames](uint32_t, int, int, uint64_t seq) { return (*frames)[seq % frames->size()]; };
  return config;
}

}  // namespace hanimcap::capture
