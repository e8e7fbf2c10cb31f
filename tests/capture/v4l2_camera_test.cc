// capture::V4L2Camera driven through the V4L2 API against the fake UVC device on a simulated clock:
// what arrives (bytes, sequence numbers, timestamps), what is counted (drops, error and truncated
// frames), how failures read, and what the driver granted.
#include "capture/v4l2_camera.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "capture/fake_uvc_device.h"
#include "tests/option_check_util.h"

namespace hanimcap::capture {
namespace {

constexpr int64_t kPeriod30 = 33'333'333;  // ns, 1/30 s as the fake's frame interval

// A JPEG-framed payload that names its frame: SOI, the sequence number, filler, EOI.
std::vector<uint8_t> Payload(uint64_t seq) {
  std::vector<uint8_t> p = {0xff, 0xd8};
  for (int i = 0; i < 8; ++i) p.push_back(static_cast<uint8_t>(seq >> (8 * i)));
  p.resize(1000 + seq % 7, static_cast<uint8_t>(seq));
  p.push_back(0xff);
  p.push_back(0xd9);
  return p;
}

FakeUvcConfig Config() {
  FakeUvcConfig c = DefaultFakeConfig();
  c.content = [](uint32_t fourcc, int w, int h, uint64_t seq) {
    if (fourcc == V4L2_PIX_FMT_MJPEG) return Payload(seq);
    std::vector<uint8_t> raw(static_cast<size_t>(w) * h * (fourcc == V4L2_PIX_FMT_YUYV ? 2 : 1));
    for (size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<uint8_t>(i * 7 + seq);
    return raw;
  };
  return c;
}

V4L2CameraOptions Options() {
  V4L2CameraOptions o;
  o.width = 1280;
  o.height = 720;
  o.fps = 30;
  return o;
}

std::vector<Frame> ReadFrames(V4L2Camera& camera, size_t n) {
  std::vector<Frame> frames;
  while (frames.size() < n) {
    std::optional<Frame> f = camera.Next();
    if (!f) break;
    frames.push_back(std::move(*f));
  }
  return frames;
}

TEST(V4L2Camera, FramesSequenceNumbersAndTimestampsArriveIntact) {
  SimulatedClock clock;
  FakeUvcDevice device(Config(), clock);
  V4L2Camera camera(device, "/dev/video0", Options());
  EXPECT_EQ(camera.granted().width, 1280);
  EXPECT_EQ(camera.granted().height, 720);
  EXPECT_DOUBLE_EQ(camera.granted().fps, 30);
  EXPECT_EQ(camera.granted().format, PixelFormat::kMjpeg);
  EXPECT_GE(camera.granted().buffers, 4);
  const std::vector<Frame> frames = ReadFrames(camera, 90);
  ASSERT_EQ(frames.size(), 90u) << camera.error();
  for (size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].seq, k);
    EXPECT_EQ(frames[k].data, Payload(k)) << k;
    // Zero jitter: the timestamps are the frame starts, a period apart, to the microsecond of a
    // struct timeval.
    EXPECT_NEAR(static_cast<double>(frames[k].t_ns - frames[0].t_ns), static_cast<double>(k) * 1e9 / 30, 1000) << k;
    // The host saw each frame no earlier than its latency (20 ms by default) after its start.
    EXPECT_GE(frames[k].host_t_ns - frames[k].t_ns, FakeTiming{}.latency_ns) << k;
  }
  const V4L2CameraStats s = camera.stats();
  EXPECT_EQ(s.frames, 90u);
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_EQ(device.stats().dropped_no_buffer, 0u);
}

TEST(V4L2Camera, DropsErrorFramesAndTruncatedJpegAreCountedAndSkipped) {
  SimulatedClock clock;
  FakeUvcConfig config = Config();
  config.faults.drop = {5, 6, 40};
  config.faults.error = {10, 11};
  config.faults.truncate = {20};
  FakeUvcDevice device(config, clock);
  V4L2Camera camera(device, "/dev/video0", Options());
  const std::vector<Frame> frames = ReadFrames(camera, 44);  // seq 0..49 minus the 6 faults
  ASSERT_EQ(frames.size(), 44u) << camera.error();
  EXPECT_EQ(frames.back().seq, 49u);
  for (const Frame& f : frames) {
    for (uint64_t bad : {5, 6, 10, 11, 20, 40}) EXPECT_NE(f.seq, bad);
    EXPECT_EQ(f.data, Payload(f.seq));
  }
  const V4L2CameraStats s = camera.stats();
  EXPECT_EQ(s.dropped, 3u);  // the sequence gaps only; error and truncated frames arrived
  EXPECT_EQ(s.error_frames, 2u);
  EXPECT_EQ(s.truncated_jpeg, 1u);
  EXPECT_EQ(s.frames, 44u);
}

TEST(V4L2Camera, ASlowConsumerSeesTheDriversDropsAsSequenceGaps) {
  SimulatedClock clock;
  FakeUvcConfig config = Config();
  config.faults.slow_consumer_ns = 3 * kPeriod30;  // every frame taken costs three frame periods
  FakeUvcDevice device(config, clock);
  V4L2Camera camera(device, "/dev/video0", Options());
  const std::vector<Frame> frames = ReadFrames(camera, 60);
  ASSERT_EQ(frames.size(), 60u) << camera.error();
  const FakeUvcStats fake = device.stats();
  EXPECT_GT(fake.dropped_no_buffer, 0u);
  // Every frame the driver dropped for want of a buffer is a gap we counted, up to the last one seen.
  EXPECT_EQ(camera.stats().dropped + frames.size(), frames.back().seq + 1);
  EXPECT_LE(camera.stats().dropped, fake.dropped_no_buffer);
}

TEST(V4L2Camera, UnplugMidStreamStopsWithAClearMessage) {
  SimulatedClock clock;
  FakeUvcConfig config = Config();
  config.faults.unplug_at = 15;
  FakeUvcDevice device(config, clock);
  V4L2Camera camera(device, "/dev/video0", Options());
  const std::vector<Frame> frames = ReadFrames(camera, 100);
  EXPECT_EQ(frames.size(), 15u);
  EXPECT_FALSE(camera.Next().has_value());
  EXPECT_NE(camera.error().find("unplugged"), std::string::npos) << camera.error();
  EXPECT_NE(camera.error().find("/dev/video0"), std::string::npos) << camera.error();
}

TEST(V4L2Camera, BusyAndBandwidthFailuresSayWhatToDo) {
  SimulatedClock clock;
  FakeUvcConfig busy = Config();
  busy.faults.busy = true;
  FakeUvcDevice busy_device(busy, clock);
  try {
    V4L2Camera camera(busy_device, "/dev/video0", Options());
    FAIL() << "a busy camera opened";
  } catch (const V4L2Error& e) {
    EXPECT_NE(std::string(e.what()).find("another program"), std::string::npos) << e.what();
  }
  FakeUvcConfig narrow = Config();
  narrow.faults.no_bandwidth = true;
  FakeUvcDevice narrow_device(narrow, clock);
  try {
    V4L2Camera camera(narrow_device, "/dev/video0", Options());
    FAIL() << "streaming started without bandwidth";
  } catch (const V4L2Error& e) {
    EXPECT_NE(std::string(e.what()).find("USB bandwidth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("MJPG 1280x720"), std::string::npos) << e.what();
  }
  FakeUvcDevice device(Config(), clock);
  try {
    V4L2Camera camera(device, "/dev/video7", Options());
    FAIL() << "opened a device that is not there";
  } catch (const V4L2Error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/video7: cannot open: no such device"), std::string::npos) << e.what();
  }
}

TEST(V4L2Camera, SettingsTheDriverChangesAreReadBackAndReported) {
  SimulatedClock clock;
  FakeUvcDevice device(Config(), clock);
  V4L2CameraOptions o = Options();
  o.width = 1000;
  o.height = 700;
  o.fps = 60;
  o.exposure_us = 500'000;  // 5000 units: above the range's 2047
  o.gain = 300;             // above 255
  V4L2Camera camera(device, "/dev/video0", o);
  const V4L2Granted& g = camera.granted();
  EXPECT_EQ(g.width, 1280);  // the nearest MJPEG size offered
  EXPECT_EQ(g.height, 720);
  EXPECT_DOUBLE_EQ(g.fps, 30);  // 1280x720 MJPEG offers 30 and 15
  auto has_note = [&](const std::string& text) {
    for (const std::string& n : g.notes)
      if (n.find(text) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has_note("asked 1000x700, the driver gave 1280x720"));
  EXPECT_TRUE(has_note("asked 60 fps, the driver gave 30 fps"));
  EXPECT_TRUE(has_note("exposure (100 us units): asked 5000, the driver set 2047"));
  EXPECT_TRUE(has_note("gain: asked 300, the driver set 255"));
  EXPECT_EQ(device.control(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(device.control(V4L2_CID_EXPOSURE_ABSOLUTE), 2047);
  EXPECT_EQ(device.control(V4L2_CID_EXPOSURE_AUTO_PRIORITY), 0);
  EXPECT_EQ(device.control(V4L2_CID_FOCUS_AUTO), 0);
  EXPECT_EQ(device.control(V4L2_CID_AUTO_WHITE_BALANCE), 0);
  bool exposure_read_back = false;
  for (const ControlSetting& c : g.controls)
    if (c.name == "Exposure Time, Absolute") exposure_read_back = c.asked == 5000 && c.got == 2047;
  EXPECT_TRUE(exposure_read_back);
}

TEST(V4L2Camera, YuyvIsRecordedAsItsLumaPlane) {
  SimulatedClock clock;
  FakeUvcConfig config = Config();
  config.formats.erase(std::remove_if(config.formats.begin(), config.formats.end(),
                                      [](const FakeFormat& f) { return f.fourcc != V4L2_PIX_FMT_YUYV; }),
                       config.formats.end());
  ASSERT_EQ(config.formats.size(), 1u);
  FakeUvcDevice device(config, clock);
  V4L2CameraOptions o = Options();
  o.width = 640;
  o.height = 480;
  V4L2Camera camera(device, "/dev/video0", o);
  EXPECT_EQ(camera.granted().fourcc, static_cast<uint32_t>(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(camera.granted().format, PixelFormat::kGray8);
  const std::vector<Frame> frames = ReadFrames(camera, 3);
  ASSERT_EQ(frames.size(), 3u) << camera.error();
  for (const Frame& f : frames) {
    ASSERT_EQ(f.data.size(), 640u * 480u);
    for (size_t i : {size_t{0}, size_t{1}, size_t{641}, size_t{640 * 480 - 1}})
      EXPECT_EQ(f.data[i], static_cast<uint8_t>(2 * i * 7 + f.seq)) << i;  // every other byte: Y0 U Y1 V
  }
}

TEST(V4L2Camera, DescribeDeviceListsFormatsSizesRatesAndControls) {
  SimulatedClock clock;
  FakeUvcDevice device(Config(), clock);
  const DeviceDescription d = DescribeDevice(device, "/dev/video0");
  EXPECT_TRUE(d.capture);
  EXPECT_EQ(d.card, "Fake UVC Camera");
  ASSERT_GE(d.formats.size(), 2u);
  EXPECT_EQ(d.formats[0].fourcc, "MJPG");
  bool hd30 = false;
  for (const DeviceFrameSize& s : d.formats[0].sizes)
    if (s.width == 1280 && s.height == 720) hd30 = !s.fps.empty() && s.fps[0] == 30;
  EXPECT_TRUE(hd30);
  bool exposure = false, menu = false;
  for (const DeviceControl& c : d.controls) {
    if (c.name == "Exposure Time, Absolute") exposure = c.minimum == 3 && c.maximum == 2047 && c.type == "int";
    if (c.name == "Auto Exposure") menu = c.type == "menu" && c.menu.size() == 2;
  }
  EXPECT_TRUE(exposure);
  EXPECT_TRUE(menu);
}

TEST(V4L2CameraOptionsCheck, RefusesEachBadValueByName) {
  using test_util::CheckMessage;
  EXPECT_EQ(CheckMessage(V4L2CameraOptions{}), "");
  V4L2CameraOptions options;
  options.width = 0;
  EXPECT_EQ(CheckMessage(options), "V4L2CameraOptions::width = 0: must be at least 1");
  options = {};
  options.height = -720;
  EXPECT_EQ(CheckMessage(options), "V4L2CameraOptions::height = -720: must be at least 1");
  options = {};
  options.fps = 0;
  EXPECT_EQ(CheckMessage(options), "V4L2CameraOptions::fps = 0: must be positive and finite");
  options.fps = 29.97;
  EXPECT_EQ(CheckMessage(options), "");
  options = {};
  options.exposure_us = -100;
  EXPECT_EQ(CheckMessage(options), "V4L2CameraOptions::exposure_us = -100: must be positive and finite when set");
  options.exposure_us = 500'000;  // more than the camera's range: the driver clamps it
  EXPECT_EQ(CheckMessage(options), "");
  options = {};
  options.stall_timeout_ms = 0;
  EXPECT_EQ(CheckMessage(options), "V4L2CameraOptions::stall_timeout_ms = 0: must be at least 1");
  options = {};
  options.buffers = 100;  // clamped to 4-8
  EXPECT_EQ(CheckMessage(options), "");
}

TEST(V4L2CameraOptionsCheck, TheCameraNamesTheBadFieldWithoutOpeningTheDevice) {
  SimulatedClock clock;
  FakeUvcDevice device(Config(), clock);
  V4L2CameraOptions options = Options();
  options.fps = -30;
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] { V4L2Camera camera(device, "/dev/video0", options); }),
            "V4L2CameraOptions::fps = -30: must be positive and finite");
  EXPECT_EQ(device.stats().produced, 0u);
  V4L2Camera camera(device, "/dev/video0", Options());  // the device is free
  EXPECT_EQ(camera.granted().width, 1280);
}

}  // namespace
}  // namespace hanimcap::capture
