#include "capture/fake_uvc_device.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "capture/gray_decoder.h"
#include "capture/session_reader.h"

namespace hanimcap::capture {
namespace {

constexpr uint32_t kCapture = V4L2_BUF_TYPE_VIDEO_CAPTURE;
constexpr uint32_t kTsFlags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
constexpr int64_t kStart = SimulatedClock::kDefaultStartNs;

// 0 or the errno of a failed ioctl.
int Call(V4L2Syscalls& sys, int fd, unsigned long request, void* arg) {
  errno = 0;
  return sys.Ioctl(fd, request, arg) == 0 ? 0 : errno;
}

v4l2_pix_format Pix(uint32_t fourcc, uint32_t width, uint32_t height) {
  v4l2_pix_format pix{};
  pix.pixelformat = fourcc;
  pix.width = width;
  pix.height = height;
  return pix;
}

v4l2_requestbuffers Req(uint32_t count, uint32_t memory) {
  v4l2_requestbuffers req{};
  req.count = count;
  req.type = kCapture;
  req.memory = memory;
  return req;
}

int64_t TimestampUs(const v4l2_buffer& b) { return int64_t(b.timestamp.tv_sec) * 1'000'000 + b.timestamp.tv_usec; }

// Frame k's start of exposure as the model in fake_uvc_device.h defines it.
int64_t ExposureNs(int64_t streamon_ns, double fps, double drift_ppm, uint64_t k) {
  const double period = 1e9 / fps * (1 + drift_ppm * 1e-6);
  return streamon_ns + std::llround(period) + std::llround(double(k) * period);
}

// Bytes that differ per frame and per size, so a payload mix-up shows.
std::vector<uint8_t> Content(uint32_t, int width, int, uint64_t seq) {
  std::vector<uint8_t> bytes(1000 + seq * 7 + width);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>(i * 31 + seq * 17);
  return bytes;
}

// A device streaming from one fd: REQBUFS, QUERYBUF, mmap and QBUF of every buffer, STREAMON.
class FakeStream {
 public:
  FakeStream(FakeUvcDevice& dev, int fd, uint32_t count, bool streamon = true) : dev_(dev), fd_(fd) {
    v4l2_requestbuffers req = Req(count, V4L2_MEMORY_MMAP);
    EXPECT_EQ(Call(dev, fd, VIDIOC_REQBUFS, &req), 0);
    for (uint32_t i = 0; i < req.count; ++i) {
      v4l2_buffer b{};
      b.type = kCapture;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      EXPECT_EQ(Call(dev, fd, VIDIOC_QUERYBUF, &b), 0);
      void* p = dev.Mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, b.m.offset);
      EXPECT_NE(p, MAP_FAILED);
      maps_.push_back({static_cast<uint8_t*>(p), b.length});
      EXPECT_EQ(Call(dev, fd, VIDIOC_QBUF, &b), 0);
    }
    if (streamon) {
      int type = kCapture;
      streamon_ns_ = dev.MonotonicNs();
      EXPECT_EQ(Call(dev, fd, VIDIOC_STREAMON, &type), 0);
    }
  }
  ~FakeStream() {
    for (auto& [p, n] : maps_) dev_.Munmap(p, n);
  }

  // The next buffer, or nullopt with the errno in *err.
  std::optional<v4l2_buffer> Dequeue(int* err = nullptr) {
    v4l2_buffer b{};
    b.type = kCapture;
    b.memory = V4L2_MEMORY_MMAP;
    const int e = Call(dev_, fd_, VIDIOC_DQBUF, &b);
    if (err) *err = e;
    if (e) return std::nullopt;
    return b;
  }
  // Polls (up to 1 s) and dequeues.
  std::optional<v4l2_buffer> Next(int* err = nullptr) {
    pollfd p{fd_, POLLIN, 0};
    dev_.Poll(&p, 1, 1000);
    return Dequeue(err);
  }
  int Requeue(v4l2_buffer b) { return Call(dev_, fd_, VIDIOC_QBUF, &b); }
  std::vector<uint8_t> Payload(const v4l2_buffer& b) const {
    const uint8_t* p = maps_.at(b.index).first;
    return {p, p + b.bytesused};
  }
  int64_t streamon_ns() const { return streamon_ns_; }
  size_t size() const { return maps_.size(); }
  uint8_t* memory(size_t i) const { return maps_.at(i).first; }

 private:
  FakeUvcDevice& dev_;
  int fd_;
  std::vector<std::pair<uint8_t*, size_t>> maps_;
  int64_t streamon_ns_ = 0;
};

class FakeUvcTest : public ::testing::Test {
 protected:
  void Make(FakeUvcConfig config) {
    dev_ = std::make_unique<FakeUvcDevice>(std::move(config), clock_);
    fd_ = dev_->Open("/dev/video0", O_RDWR | O_NONBLOCK);
    ASSERT_GE(fd_, 0);
  }
  int Call(unsigned long request, void* arg) { return capture::Call(*dev_, fd_, request, arg); }
  // S_FMT then S_PARM; returns what was granted.
  std::pair<v4l2_pix_format, int> Set(uint32_t fourcc, int width, int height, int fps) {
    v4l2_format f{};
    f.type = kCapture;
    f.fmt.pix = Pix(fourcc, width, height);
    EXPECT_EQ(Call(VIDIOC_S_FMT, &f), 0);
    v4l2_streamparm p{};
    p.type = kCapture;
    p.parm.capture.timeperframe = {1, static_cast<uint32_t>(fps)};
    EXPECT_EQ(Call(VIDIOC_S_PARM, &p), 0);
    EXPECT_EQ(p.parm.capture.timeperframe.numerator, 1u);
    return {f.fmt.pix, int(p.parm.capture.timeperframe.denominator)};
  }

  SimulatedClock clock_;
  std::unique_ptr<FakeUvcDevice> dev_;
  int fd_ = -1;
};

TEST_F(FakeUvcTest, CapabilitiesAndEnumeration) {
  Make(DefaultFakeConfig());
  v4l2_capability cap{};
  ASSERT_EQ(Call(VIDIOC_QUERYCAP, &cap), 0);
  EXPECT_STREQ(reinterpret_cast<char*>(cap.driver), "uvcvideo");
  EXPECT_STREQ(reinterpret_cast<char*>(cap.card), "Fake UVC Camera");
  EXPECT_EQ(cap.device_caps, uint32_t(V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING));
  EXPECT_EQ(cap.capabilities, cap.device_caps | V4L2_CAP_DEVICE_CAPS);

  std::vector<std::pair<uint32_t, uint32_t>> formats;
  v4l2_fmtdesc d{};
  for (d.type = kCapture; Call(VIDIOC_ENUM_FMT, &d) == 0; ++d.index) formats.push_back({d.pixelformat, d.flags});
  EXPECT_EQ(formats, (std::vector<std::pair<uint32_t, uint32_t>>{{V4L2_PIX_FMT_MJPEG, V4L2_FMT_FLAG_COMPRESSED},
                                                                 {V4L2_PIX_FMT_YUYV, 0}}));
  std::vector<std::pair<int, int>> sizes;
  v4l2_frmsizeenum s{};
  for (s.pixel_format = V4L2_PIX_FMT_MJPEG; Call(VIDIOC_ENUM_FRAMESIZES, &s) == 0; ++s.index) {
    EXPECT_EQ(s.type, uint32_t(V4L2_FRMSIZE_TYPE_DISCRETE));
    sizes.push_back({int(s.discrete.width), int(s.discrete.height)});
  }
  EXPECT_EQ(sizes, (std::vector<std::pair<int, int>>{{1920, 1080}, {1280, 720}, {640, 480}}));
  EXPECT_EQ(errno, EINVAL);
  std::vector<uint32_t> rates;
  v4l2_frmivalenum iv{};
  iv.pixel_format = V4L2_PIX_FMT_MJPEG;
  iv.width = 640;
  iv.height = 480;
  for (; Call(VIDIOC_ENUM_FRAMEINTERVALS, &iv) == 0; ++iv.index) {
    EXPECT_EQ(iv.discrete.numerator, 1u);
    rates.push_back(iv.discrete.denominator);
  }
  EXPECT_EQ(rates, (std::vector<uint32_t>{60, 30, 15}));
  iv = {};
  iv.pixel_format = V4L2_PIX_FMT_MJPEG;
  iv.width = 1000;  // not an offered size
  iv.height = 700;
  EXPECT_EQ(Call(VIDIOC_ENUM_FRAMEINTERVALS, &iv), EINVAL);

  EXPECT_EQ(Call(VIDIOC_G_STD, &cap), ENOTTY);
  EXPECT_EQ(capture::Call(*dev_, fd_ + 100, VIDIOC_QUERYCAP, &cap), EBADF);
  errno = 0;
  EXPECT_EQ(dev_->Open("/dev/video1", O_RDWR), -1);
  EXPECT_EQ(errno, ENOENT);
}

TEST_F(FakeUvcTest, NegotiatesTheNearestFormatAndRate) {
  Make(DefaultFakeConfig());
  auto [pix, fps] = Set(V4L2_PIX_FMT_MJPEG, 1000, 700, 60);
  EXPECT_EQ(pix.width, 1280u);
  EXPECT_EQ(pix.height, 720u);
  EXPECT_EQ(pix.pixelformat, uint32_t(V4L2_PIX_FMT_MJPEG));
  EXPECT_EQ(pix.bytesperline, 0u);  // uvcvideo: compressed
  EXPECT_EQ(pix.sizeimage, 1280u * 720 * 2);
  EXPECT_EQ(pix.field, uint32_t(V4L2_FIELD_NONE));
  EXPECT_EQ(fps, 30);  // 60 is offered at 640x480 only

  v4l2_format g{};
  g.type = kCapture;
  ASSERT_EQ(Call(VIDIOC_G_FMT, &g), 0);
  EXPECT_EQ(g.fmt.pix.width, 1280u);
  EXPECT_EQ(g.fmt.pix.height, 720u);
  v4l2_streamparm p{};
  p.type = kCapture;
  ASSERT_EQ(Call(VIDIOC_G_PARM, &p), 0);
  EXPECT_EQ(p.parm.capture.capability, uint32_t(V4L2_CAP_TIMEPERFRAME));
  EXPECT_EQ(p.parm.capture.timeperframe.denominator, 30u);

  // 640x480 offers 60; a later switch to 720p keeps the nearest rate it has.
  EXPECT_EQ(Set(V4L2_PIX_FMT_MJPEG, 640, 480, 60).second, 60);
  v4l2_format f{};
  f.type = kCapture;
  f.fmt.pix = Pix(V4L2_PIX_FMT_MJPEG, 1280, 720);
  ASSERT_EQ(Call(VIDIOC_S_FMT, &f), 0);
  ASSERT_EQ(Call(VIDIOC_G_PARM, &p), 0);
  EXPECT_EQ(p.parm.capture.timeperframe.denominator, 30u);

  // An unoffered fourcc gets the first format; TRY_FMT changes nothing.
  f.fmt.pix = Pix(V4L2_PIX_FMT_H264, 1920, 1080);
  ASSERT_EQ(Call(VIDIOC_TRY_FMT, &f), 0);
  EXPECT_EQ(f.fmt.pix.pixelformat, uint32_t(V4L2_PIX_FMT_MJPEG));
  EXPECT_EQ(f.fmt.pix.width, 1920u);
  ASSERT_EQ(Call(VIDIOC_G_FMT, &g), 0);
  EXPECT_EQ(g.fmt.pix.width, 1280u);

  auto [yuyv, yuyv_fps] = Set(V4L2_PIX_FMT_YUYV, 1280, 720, 30);
  EXPECT_EQ(yuyv.bytesperline, 2560u);
  EXPECT_EQ(yuyv.sizeimage, 2560u * 720);
  EXPECT_EQ(yuyv_fps, 10);

  f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  EXPECT_EQ(Call(VIDIOC_S_FMT, &f), EINVAL);
}

TEST_F(FakeUvcTest, ControlsAreEnumeratedClampedAndRounded) {
  Make(DefaultFakeConfig());
  std::vector<std::string> names;
  v4l2_queryctrl q{};
  uint32_t last_id = 0;
  for (q.id = V4L2_CTRL_FLAG_NEXT_CTRL; Call(VIDIOC_QUERYCTRL, &q) == 0; q.id |= V4L2_CTRL_FLAG_NEXT_CTRL) {
    EXPECT_GT(q.id, last_id);
    last_id = q.id;
    names.push_back(reinterpret_cast<char*>(q.name));
  }
  EXPECT_EQ(errno, EINVAL);
  // Ascending ids: the user class (brightness, white balance, gain) before the camera class.
  EXPECT_EQ(names, (std::vector<std::string>{"Brightness", "White Balance, Automatic", "Gain", "Auto Exposure",
                                             "Exposure Time, Absolute", "Exposure, Dynamic Framerate",
                                             "Focus, Automatic Continuous"}));

  q = {};
  q.id = V4L2_CID_EXPOSURE_ABSOLUTE;
  ASSERT_EQ(Call(VIDIOC_QUERYCTRL, &q), 0);
  EXPECT_EQ(q.minimum, 3);
  EXPECT_EQ(q.maximum, 2047);
  EXPECT_EQ(q.default_value, 156);
  EXPECT_TRUE(q.flags & V4L2_CTRL_FLAG_INACTIVE);  // auto exposure is on

  v4l2_querymenu m{};
  m.id = V4L2_CID_EXPOSURE_AUTO;
  m.index = V4L2_EXPOSURE_MANUAL;
  ASSERT_EQ(Call(VIDIOC_QUERYMENU, &m), 0);
  EXPECT_STREQ(reinterpret_cast<char*>(m.name), "Manual Mode");
  m.index = V4L2_EXPOSURE_SHUTTER_PRIORITY;
  EXPECT_EQ(Call(VIDIOC_QUERYMENU, &m), EINVAL);

  auto set = [&](uint32_t id, int32_t value, int32_t* got) {
    v4l2_control c{id, value};
    const int err = Call(VIDIOC_S_CTRL, &c);
    *got = c.value;
    return err;
  };
  int32_t got = 0;
  EXPECT_EQ(set(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, &got), 0);
  EXPECT_EQ(set(V4L2_CID_EXPOSURE_ABSOLUTE, 5000, &got), 0);
  EXPECT_EQ(got, 2047);
  v4l2_control c{V4L2_CID_EXPOSURE_ABSOLUTE, 0};
  ASSERT_EQ(Call(VIDIOC_G_CTRL, &c), 0);
  EXPECT_EQ(c.value, 2047);
  EXPECT_EQ(dev_->control(V4L2_CID_EXPOSURE_ABSOLUTE), 2047);
  EXPECT_EQ(set(V4L2_CID_EXPOSURE_ABSOLUTE, 1, &got), 0);
  EXPECT_EQ(got, 3);
  EXPECT_EQ(set(V4L2_CID_BRIGHTNESS, -100, &got), 0);
  EXPECT_EQ(got, -64);
  EXPECT_EQ(set(V4L2_CID_FOCUS_AUTO, 7, &got), 0);
  EXPECT_EQ(got, 1);
  q = {};
  q.id = V4L2_CID_EXPOSURE_ABSOLUTE;
  ASSERT_EQ(Call(VIDIOC_QUERYCTRL, &q), 0);
  EXPECT_FALSE(q.flags & V4L2_CTRL_FLAG_INACTIVE);  // manual exposure now

  // Menus: a value between the first and last entries that is not one of them is EINVAL, one
  // outside them ERANGE (uvc_ctrl_set).
  EXPECT_EQ(set(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_SHUTTER_PRIORITY, &got), EINVAL);
  EXPECT_EQ(set(V4L2_CID_EXPOSURE_AUTO, 7, &got), ERANGE);
  EXPECT_EQ(dev_->control(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(set(V4L2_CID_ZOOM_ABSOLUTE, 1, &got), EINVAL);
  c.id = V4L2_CID_ZOOM_ABSOLUTE;
  EXPECT_EQ(Call(VIDIOC_G_CTRL, &c), EINVAL);
}

TEST_F(FakeUvcTest, BufferCycleFollowsTheTimeModel) {
  FakeUvcConfig config = DefaultFakeConfig();
  config.content = Content;
  Make(config);
  const auto [pix, fps] = Set(V4L2_PIX_FMT_MJPEG, 640, 480, 30);
  ASSERT_EQ(fps, 30);
  clock_.Advance(123'456'789);  // STREAMON at an uneven time

  FakeStream stream(*dev_, fd_, 4, /*streamon=*/false);
  ASSERT_EQ(stream.size(), 4u);
  for (uint32_t i = 0; i < 4; ++i) {
    v4l2_buffer b{};
    b.type = kCapture;
    b.index = i;
    ASSERT_EQ(Call(VIDIOC_QUERYBUF, &b), 0);
    EXPECT_EQ(b.m.offset % sysconf(_SC_PAGESIZE), 0u);
    EXPECT_EQ(b.length, pix.sizeimage);
    EXPECT_EQ(b.flags, kTsFlags | V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_QUEUED);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(stream.memory(i)) % sysconf(_SC_PAGESIZE), 0u);
  }
  int err = 0;
  EXPECT_FALSE(stream.Dequeue(&err));
  EXPECT_EQ(err, EINVAL);  // not streaming
  pollfd p{fd_, POLLIN, 0};
  EXPECT_EQ(dev_->Poll(&p, 1, 0), 1);
  EXPECT_EQ(p.revents, POLLERR);

  const int64_t on = clock_.Now();
  int type = kCapture;
  ASSERT_EQ(Call(VIDIOC_STREAMON, &type), 0);
  EXPECT_EQ(dev_->Poll(&p, 1, 0), 0);  // nothing yet

  // Frame 0 can be dequeued at exposure + latency: poll sleeps exactly until then.
  const int64_t latency = FakeTiming().latency_ns;
  ASSERT_EQ(dev_->Poll(&p, 1, 1000), 1);
  EXPECT_EQ(p.revents, POLLIN);
  EXPECT_EQ(clock_.Now(), ExposureNs(on, 30, 0, 0) + latency);

  for (uint64_t k = 0; k < 10; ++k) {
    auto b = stream.Next();
    ASSERT_TRUE(b);
    EXPECT_EQ(b->sequence, k);
    EXPECT_EQ(b->flags, kTsFlags | V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_DONE);
    EXPECT_EQ(b->field, uint32_t(V4L2_FIELD_NONE));
    EXPECT_EQ(b->index, k % 4);
    EXPECT_EQ(TimestampUs(*b), ExposureNs(on, 30, 0, k) / 1000);  // zero jitter: exact
    EXPECT_EQ(stream.Payload(*b), Content(V4L2_PIX_FMT_MJPEG, 640, 480, k));
    EXPECT_FALSE(stream.Dequeue(&err));  // one frame at a time: dequeued as soon as it arrives
    EXPECT_EQ(err, EAGAIN);
    v4l2_buffer after{};
    after.type = kCapture;
    after.index = b->index;
    ASSERT_EQ(Call(VIDIOC_QUERYBUF, &after), 0);
    EXPECT_EQ(after.flags, kTsFlags | V4L2_BUF_FLAG_MAPPED);
    EXPECT_EQ(stream.Requeue(*b), 0);
    EXPECT_EQ(stream.Requeue(*b), EINVAL);  // already queued
  }

  // Late consumer: three frames waiting, dequeued in order until EAGAIN.
  clock_.Advance(100'000'000);
  std::vector<uint32_t> seqs;
  while (auto b = stream.Dequeue(&err)) {
    seqs.push_back(b->sequence);
    stream.Requeue(*b);
  }
  EXPECT_EQ(err, EAGAIN);
  EXPECT_EQ(seqs, (std::vector<uint32_t>{10, 11, 12}));

  // The stream belongs to the handle that asked for the buffers.
  const int other = dev_->Open("/dev/video0", O_RDWR);
  ASSERT_GE(other, 0);
  v4l2_buffer b{};
  b.type = kCapture;
  EXPECT_EQ(capture::Call(*dev_, other, VIDIOC_DQBUF, &b), EBUSY);
  EXPECT_EQ(dev_->Close(other), 0);

  ASSERT_EQ(Call(VIDIOC_STREAMOFF, &type), 0);
  for (uint32_t i = 0; i < 4; ++i) {
    v4l2_buffer q{};
    q.type = kCapture;
    q.index = i;
    ASSERT_EQ(Call(VIDIOC_QUERYBUF, &q), 0);
    EXPECT_EQ(q.flags, kTsFlags | V4L2_BUF_FLAG_MAPPED);  // STREAMOFF hands every buffer back
  }
  const FakeUvcStats stats = dev_->stats();
  EXPECT_EQ(stats.delivered, 13u);
  EXPECT_EQ(stats.produced, 13u);
  EXPECT_EQ(stats.dropped_no_buffer, 0u);
}

TEST_F(FakeUvcTest, BlockingDequeueWaitsOnTheClock) {
  FakeUvcConfig config = DefaultFakeConfig();
  config.content = Content;
  dev_ = std::make_unique<FakeUvcDevice>(config, clock_);
  fd_ = dev_->Open("/dev/video0", O_RDWR);  // blocking
  ASSERT_GE(fd_, 0);
  FakeStream stream(*dev_, fd_, 2);
  for (uint64_t k = 0; k < 3; ++k) {
    auto b = stream.Dequeue();
    ASSERT_TRUE(b);
    EXPECT_EQ(b->sequence, k);
    EXPECT_EQ(clock_.Now(), ExposureNs(stream.streamon_ns(), 30, 0, k) + FakeTiming().latency_ns);
    stream.Requeue(*b);
  }
}

// All buffers in the consumer's hands: frames arriving then are lost, as sequence gaps.
TEST_F(FakeUvcTest, SlowConsumerMakesTheDriverDropFrames) {
  FakeUvcConfig config = DefaultFakeConfig();
  config.content = Content;
  config.faults.slow_consumer_ns = 100'000'000;  // 3 frame periods at 30 fps
  Make(config);
  FakeStream stream(*dev_, fd_, 2);
  std::vector<uint32_t> seqs;
  for (int i = 0; i < 30; ++i) {
    auto b = stream.Next();
    ASSERT_TRUE(b);
    seqs.push_back(b->sequence);
    stream.Requeue(*b);
  }
  // Take what is left without giving buffers back, so that every frame is accounted for.
  int err = 0;
  while (auto b = stream.Dequeue(&err)) seqs.push_back(b->sequence);
  ASSERT_EQ(err, EAGAIN);

  const FakeUvcStats stats = dev_->stats();
  uint64_t gaps = 0;
  for (size_t i = 1; i < seqs.size(); ++i) {
    ASSERT_GT(seqs[i], seqs[i - 1]);
    gaps += seqs[i] - seqs[i - 1] - 1;
  }
  gaps += stats.produced - 1 - seqs.back();  // lost after the last frame taken
  EXPECT_EQ(stats.delivered, seqs.size());
  EXPECT_EQ(stats.produced, stats.delivered + stats.dropped_no_buffer);
  EXPECT_EQ(gaps, stats.dropped_no_buffer);
  EXPECT_EQ(stats.dropped_injected, 0u);
  // Each 100 ms dequeue spans 3 periods with one buffer queued: 1 frame kept, 2 lost per cycle.
  EXPECT_GE(stats.dropped_no_buffer, 2 * 29u);
  EXPECT_EQ(seqs[2] - seqs[1], 3u);
}

TEST_F(FakeUvcTest, InjectedDropsErrorsAndTruncation) {
  FakeUvcConfig config = DefaultFakeConfig();  // the generated MJPEG test pattern
  config.faults.drop = {3};
  config.faults.error = {5};
  config.faults.truncate = {7};
  Make(config);
  Set(V4L2_PIX_FMT_MJPEG, 640, 480, 30);
  FakeStream stream(*dev_, fd_, 4);
  GrayDecoder decoder;
  std::vector<uint32_t> seqs;
  size_t full_size = 0;
  for (int i = 0; i < 9; ++i) {
    auto b = stream.Next();
    ASSERT_TRUE(b);
    seqs.push_back(b->sequence);
    const std::vector<uint8_t> jpeg = stream.Payload(*b);
    ASSERT_GE(jpeg.size(), 4u);
    const bool eoi = jpeg[jpeg.size() - 2] == 0xFF && jpeg[jpeg.size() - 1] == 0xD9;
    cv::Mat gray;
    std::string error;
    const bool decodes = decoder.Decode(jpeg.data(), jpeg.size(), PixelFormat::kMjpeg, 640, 480, &gray, &error);
    if (b->sequence == 5) {
      EXPECT_TRUE(b->flags & V4L2_BUF_FLAG_ERROR);
      EXPECT_FALSE(eoi);
    } else if (b->sequence == 7) {
      EXPECT_FALSE(b->flags & V4L2_BUF_FLAG_ERROR);
      EXPECT_FALSE(eoi);
      EXPECT_FALSE(decodes);
      EXPECT_NEAR(double(jpeg.size()), full_size / 2.0, 40);  // the COM segment's length varies
    } else {
      EXPECT_FALSE(b->flags & V4L2_BUF_FLAG_ERROR);
      EXPECT_TRUE(eoi);
      EXPECT_TRUE(decodes) << error;
      const std::string tag = "hanimcap fake seq=" + std::to_string(b->sequence);
      EXPECT_NE(std::search(jpeg.begin(), jpeg.end(), tag.begin(), tag.end()), jpeg.end());
      full_size = jpeg.size();
    }
    stream.Requeue(*b);
  }
  EXPECT_EQ(seqs, (std::vector<uint32_t>{0, 1, 2, 4, 5, 6, 7, 8, 9}));
  const FakeUvcStats stats = dev_->stats();
  EXPECT_EQ(stats.dropped_injected, 1u);
  EXPECT_EQ(stats.error_frames, 1u);
  EXPECT_EQ(stats.truncated_frames, 1u);
  EXPECT_EQ(stats.dropped_no_buffer, 0u);
}

TEST_F(FakeUvcTest, UnplugMidStream) {
  FakeUvcConfig config = DefaultFakeConfig();
  config.content = Content;
  config.faults.unplug_at = 5;
  Make(config);
  FakeStream stream(*dev_, fd_, 4);
  for (uint64_t k = 0; k < 5; ++k) {
    auto b = stream.Next();
    ASSERT_TRUE(b);
    EXPECT_EQ(b->sequence, k);
    stream.Requeue(*b);
  }
  int err = 0;
  EXPECT_FALSE(stream.Next(&err));
  EXPECT_EQ(err, ENODEV);
  pollfd p{fd_, POLLIN, 0};
  EXPECT_EQ(dev_->Poll(&p, 1, 1000), 1);
  EXPECT_EQ(p.revents, POLLERR | POLLHUP);
  v4l2_capability cap{};
  EXPECT_EQ(Call(VIDIOC_QUERYCAP, &cap), ENODEV);
  errno = 0;
  EXPECT_EQ(dev_->Mmap(4096, PROT_READ, MAP_SHARED, fd_, 0), MAP_FAILED);
  EXPECT_EQ(errno, ENODEV);
  errno = 0;
  EXPECT_EQ(dev_->Open("/dev/video0", O_RDWR), -1);
  EXPECT_EQ(errno, ENODEV);
  EXPECT_EQ(dev_->stats().produced, 5u);
  EXPECT_EQ(dev_->Munmap(stream.memory(0), 4096), 0);
  EXPECT_EQ(dev_->Close(fd_), 0);
}

// Unplug() from another thread ends a blocking wait on a real clock promptly.
TEST(FakeUvcRealClock, UnplugWakesABlockedDequeue) {
  RealClock clock;
  FakeUvcConfig config = DefaultFakeConfig();
  config.timing.latency_ns = 60'000'000'000;  // no frame arrives during the test
  FakeUvcDevice dev(config, clock);
  const int fd = dev.Open("/dev/video0", O_RDWR);
  FakeStream stream(dev, fd, 2);
  std::thread unplug([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    dev.Unplug();
  });
  const int64_t start = clock.Now();
  int err = 0;
  EXPECT_FALSE(stream.Dequeue(&err));
  const double waited_ms = (clock.Now() - start) * 1e-6;
  unplug.join();
  EXPECT_EQ(err, ENODEV);
  // 50 ms until the unplug plus at most one 20 ms re-check; 500 ms leaves room for a loaded CI.
  EXPECT_GE(waited_ms, 49);
  EXPECT_LT(waited_ms, 500);
}

TEST_F(FakeUvcTest, BusyDeviceAndSecondHandle) {
  FakeUvcConfig config = DefaultFakeConfig();
  config.faults.busy = true;
  Make(config);
  v4l2_format f{};
  f.type = kCapture;
  EXPECT_EQ(Call(VIDIOC_G_FMT, &f), 0);  // looking is allowed
  EXPECT_EQ(Call(VIDIOC_S_FMT, &f), EBUSY);
  v4l2_requestbuffers req = Req(4, V4L2_MEMORY_MMAP);
  EXPECT_EQ(Call(VIDIOC_REQBUFS, &req), EBUSY);
  int type = kCapture;
  EXPECT_EQ(Call(VIDIOC_STREAMON, &type), EBUSY);

  // Not busy elsewhere, but another handle of ours owns the stream.
  Make(DefaultFakeConfig());
  const int other = dev_->Open("/dev/video0", O_RDWR);
  ASSERT_GE(other, 0);
  ASSERT_NE(other, fd_);
  f.type = kCapture;
  ASSERT_EQ(Call(VIDIOC_S_FMT, &f), 0);
  EXPECT_EQ(capture::Call(*dev_, other, VIDIOC_S_FMT, &f), EBUSY);
  EXPECT_EQ(capture::Call(*dev_, other, VIDIOC_REQBUFS, &req), EBUSY);
  dev_->Close(fd_);  // the owner goes: the stream is free again
  EXPECT_EQ(capture::Call(*dev_, other, VIDIOC_S_FMT, &f), 0);
}

TEST_F(FakeUvcTest, NoBandwidthFailsStreamOn) {
  FakeUvcConfig config = DefaultFakeConfig();
  config.faults.no_bandwidth = true;
  Make(config);
  FakeStream stream(*dev_, fd_, 4, /*streamon=*/false);
  int type = kCapture;
  EXPECT_EQ(Call(VIDIOC_STREAMON, &type), ENOSPC);
  v4l2_buffer b{};
  b.type = kCapture;
  ASSERT_EQ(Call(VIDIOC_QUERYBUF, &b), 0);
  EXPECT_TRUE(b.flags & V4L2_BUF_FLAG_QUEUED);  // still queued, as vb2 leaves them
  pollfd p{fd_, POLLIN, 0};
  EXPECT_EQ(dev_->Poll(&p, 1, 10), 1);
  EXPECT_EQ(p.revents, POLLERR);
}

TEST_F(FakeUvcTest, BufferAllocationRules) {
  Make(DefaultFakeConfig());
  v4l2_requestbuffers req = Req(1, V4L2_MEMORY_MMAP);
  ASSERT_EQ(Call(VIDIOC_REQBUFS, &req), 0);
  EXPECT_EQ(req.count, 2u);
  req = Req(100, V4L2_MEMORY_MMAP);
  ASSERT_EQ(Call(VIDIOC_REQBUFS, &req), 0);
  EXPECT_EQ(req.count, 32u);
  req = Req(4, V4L2_MEMORY_USERPTR);
  EXPECT_EQ(Call(VIDIOC_REQBUFS, &req), EINVAL);

  FakeStream stream(*dev_, fd_, 4);
  v4l2_buffer b{};
  b.type = kCapture;
  b.index = 1;
  ASSERT_EQ(Call(VIDIOC_QUERYBUF, &b), 0);
  errno = 0;
  EXPECT_EQ(dev_->Mmap(b.length, PROT_READ, MAP_SHARED, fd_, b.m.offset + 1), MAP_FAILED);
  EXPECT_EQ(errno, EINVAL);
  EXPECT_EQ(dev_->Mmap(b.length, PROT_READ, MAP_PRIVATE, fd_, b.m.offset), MAP_FAILED);
  EXPECT_EQ(dev_->Mmap(b.length * 2, PROT_READ, MAP_SHARED, fd_, b.m.offset), MAP_FAILED);

  v4l2_format f{};
  f.type = kCapture;
  EXPECT_EQ(Call(VIDIOC_S_FMT, &f), EBUSY);  // buffers allocated
  req = Req(0, V4L2_MEMORY_MMAP);
  EXPECT_EQ(Call(VIDIOC_REQBUFS, &req), EBUSY);  // streaming
  int type = kCapture;
  ASSERT_EQ(Call(VIDIOC_STREAMOFF, &type), 0);

  // Since Linux 5.0, vb2 frees mapped MMAP buffers by orphaning them (V4L2_BUF_CAP_SUPPORTS_
  // ORPHANED_BUFS): REQBUFS(0) succeeds and the memory stays valid until it is unmapped.
  ASSERT_EQ(Call(VIDIOC_REQBUFS, &req), 0);
  EXPECT_TRUE(req.capabilities & V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS);
  stream.memory(3)[100] = 42;
  EXPECT_EQ(stream.memory(3)[100], 42);
  EXPECT_EQ(Call(VIDIOC_QUERYBUF, &b), EBUSY);  // no buffers, no privileges any more
  EXPECT_EQ(Call(VIDIOC_S_FMT, &f), 0);
}

// The device clock runs fast by drift_ppm: the period seen in the timestamps shows it to 1 ns.
TEST_F(FakeUvcTest, DriftShowsInTheTimestampPeriod) {
  for (const double drift_ppm : {50.0, -120.0}) {
    FakeUvcConfig config = DefaultFakeConfig();
    config.content = Content;
    config.timing.drift_ppm = drift_ppm;
    Make(config);
    FakeStream stream(*dev_, fd_, 4);
    // Least squares slope of timestamp (us, as V4L2 reports them) against sequence.
    const int n = 300;
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int64_t first = 0;
    for (int k = 0; k < n; ++k) {
      auto b = stream.Next();
      ASSERT_TRUE(b);
      ASSERT_EQ(b->sequence, uint32_t(k));
      if (k == 0) first = TimestampUs(*b);
      const double x = k, y = double(TimestampUs(*b) - first) * 1000;
      sx += x, sy += y, sxx += x * x, sxy += x * y;
      stream.Requeue(*b);
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double expected = 1e9 / 30 * (1 + drift_ppm * 1e-6);
    // The only error is V4L2's microsecond timestamps: ~0.2 ns of slope noise expected over 300
    // frames (0.29 us / sqrt(sum (k - mean)^2)); measured -0.000 ns (+50 ppm), +0.015 ns (-120 ppm).
    EXPECT_NEAR(slope, expected, 1.0) << "drift " << drift_ppm << " ppm";
    RecordProperty("slope_error_ns_" + std::to_string(int(drift_ppm)), std::to_string(slope - expected));
  }
}

TEST(FakeUvcJitter, IsSeededAndOfTheGivenSpread) {
  auto timestamps = [](uint64_t seed) {
    FakeUvcConfig config = DefaultFakeConfig();
    config.content = Content;
    config.timing.timestamp_jitter_ns = 200'000;
    config.timing.latency_jitter_ns = 5'000'000;
    config.timing.seed = seed;
    SimulatedClock clock;
    FakeUvcDevice dev(config, clock);
    FakeStream stream(dev, dev.Open("/dev/video0", O_RDWR | O_NONBLOCK), 4);
    std::vector<int64_t> residuals_ns;
    for (uint64_t k = 0; k < 200; ++k) {
      auto b = stream.Next();
      EXPECT_TRUE(b);
      if (!b) break;
      residuals_ns.push_back(TimestampUs(*b) * 1000 - ExposureNs(stream.streamon_ns(), 30, 0, k));
      stream.Requeue(*b);
    }
    return residuals_ns;
  };
  const std::vector<int64_t> a = timestamps(7), b = timestamps(7), c = timestamps(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  double sum = 0, sum2 = 0;
  for (int64_t r : a) sum += r, sum2 += double(r) * r;
  const double mean = sum / a.size(), sd = std::sqrt(sum2 / a.size() - mean * mean);
  // 200 samples: the standard deviation is within 5% of sigma at 1 sigma; 20% is 4 sigma.
  EXPECT_NEAR(sd, 200'000, 40'000);  // measured 196666 ns (seed 7)
  ::testing::Test::RecordProperty("timestamp_jitter_sd_ns", std::to_string(sd));
  EXPECT_NEAR(mean, 0, 4 * 200'000 / std::sqrt(200.0));
}

TEST(FakeUvcDeviceName, ParsesEveryKey) {
  EXPECT_TRUE(IsFakeDeviceName("fake:pattern"));
  EXPECT_FALSE(IsFakeDeviceName("/dev/video0"));
  const FakeDeviceSpec plain = ParseFakeDeviceName("fake:pattern");
  EXPECT_FALSE(plain.simulated_clock);
  EXPECT_EQ(plain.config.path, "fake:pattern");
  EXPECT_EQ(plain.config.formats.size(), 2u);

  const std::string name =
      "fake:pattern,clock=sim,drop=3:7,error=5,truncate=9,unplug_at=100,busy,no_bandwidth,slow_consumer_ms=50,"
      "drift_ppm=-20.5,jitter_us=100,offset_ms=2,latency_ms=30,seed=7";
  const FakeDeviceSpec spec = ParseFakeDeviceName(name);
  EXPECT_TRUE(spec.simulated_clock);
  EXPECT_EQ(spec.config.path, name);
  const FakeFaults& f = spec.config.faults;
  EXPECT_EQ(f.drop, (std::set<uint64_t>{3, 7}));
  EXPECT_EQ(f.error, (std::set<uint64_t>{5}));
  EXPECT_EQ(f.truncate, (std::set<uint64_t>{9}));
  EXPECT_EQ(f.unplug_at, 100);
  EXPECT_TRUE(f.busy);
  EXPECT_TRUE(f.no_bandwidth);
  EXPECT_EQ(f.slow_consumer_ns, 50'000'000);
  const FakeTiming& t = spec.config.timing;
  EXPECT_EQ(t.drift_ppm, -20.5);
  EXPECT_EQ(t.timestamp_jitter_ns, 100'000);
  EXPECT_EQ(t.timestamp_offset_ns, 2'000'000);
  EXPECT_EQ(t.latency_ns, 30'000'000);
  EXPECT_EQ(t.seed, 7u);

  // The opened path is the whole name.
  SimulatedClock clock;
  FakeUvcDevice dev(spec.config, clock);
  EXPECT_GE(dev.Open(name.c_str(), O_RDWR), 0);
}

TEST(FakeUvcDeviceName, RejectsBadNamesSayingWhy) {
  auto message = [](const std::string& name) {
    try {
      ParseFakeDeviceName(name);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message("/dev/video0").find("not a fake device name"), std::string::npos);
  EXPECT_NE(message("fake:").find("neither 'pattern' nor SESSION@CAMERA"), std::string::npos);
  EXPECT_NE(message("fake:walk3").find("neither 'pattern' nor SESSION@CAMERA"), std::string::npos);
  const std::string unknown = message("fake:pattern,speed=2");
  EXPECT_NE(unknown.find("unknown key 'speed'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("slow_consumer_ms=X"), std::string::npos) << unknown;  // lists the keys
  EXPECT_NE(message("fake:pattern,drop=3:x").find("drop=3:x is not a list of sequence numbers"), std::string::npos);
  EXPECT_NE(message("fake:pattern,drop=").find("is not a list of sequence numbers"), std::string::npos);
  EXPECT_NE(message("fake:pattern,unplug_at=-3").find("unplug_at=-3 is not a non-negative integer"), std::string::npos);
  EXPECT_NE(message("fake:pattern,drift_ppm=fast").find("drift_ppm=fast is not a number"), std::string::npos);
  EXPECT_NE(message("fake:pattern,clock=fast").find("expected clock=real or clock=sim"), std::string::npos);
  EXPECT_NE(message("fake:pattern,busy=1").find("busy takes no value"), std::string::npos);
  EXPECT_NE(message("fake:pattern,seed").find("expected key=value"), std::string::npos);
  EXPECT_NE(message("fake:pattern,latency_ms=-1").find("cannot be negative"), std::string::npos);
}

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

TEST(FakeUvcSession, PlaysBackACameraOfARecording) {
  SessionReaderOptions options;
  options.decode = false;
  SessionReader reader(kWalk3, options);
  const int cam = reader.FindCamera("cam1");
  ASSERT_GE(cam, 0);
  const size_t n = reader.num_frames(cam);
  ASSERT_GT(n, 2u);

  const FakeDeviceSpec spec = ParseFakeDeviceName("fake:" + kWalk3 + "@cam1,clock=sim");
  ASSERT_EQ(spec.config.formats.size(), 1u);
  const FakeFormat& format = spec.config.formats[0];
  EXPECT_EQ(format.fourcc, uint32_t(V4L2_PIX_FMT_MJPEG));
  ASSERT_EQ(format.sizes.size(), 1u);
  EXPECT_EQ(format.sizes[0].width, 1280);
  EXPECT_EQ(format.sizes[0].height, 720);
  EXPECT_EQ(format.sizes[0].fps, std::vector<int>{30});
  EXPECT_EQ(spec.config.controls.size(), DefaultFakeConfig().controls.size());
  // Frames in file order, looped.
  for (uint64_t seq : {uint64_t(0), uint64_t(1), uint64_t(n - 1), uint64_t(n), uint64_t(n + 1)})
    EXPECT_EQ(spec.config.content(V4L2_PIX_FMT_MJPEG, 1280, 720, seq), reader.ReadFrame(cam, seq % n, false).data)
        << "seq " << seq;

  SimulatedClock clock;
  FakeUvcDevice dev(spec.config, clock);
  const int fd = dev.Open(spec.config.path.c_str(), O_RDWR | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  FakeStream stream(dev, fd, 4);
  auto b = stream.Next();
  ASSERT_TRUE(b);
  EXPECT_EQ(stream.Payload(*b), reader.ReadFrame(cam, 0, false).data);

  try {
    FakeConfigFromSession(kWalk3, "cam9");
    ADD_FAILURE() << "cam9 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the session has cam0, cam1, cam2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FakeConfigFromSession(kWalk3 + "_missing", "cam0"), SessionError);
}

}  // namespace
}  // namespace hanimcap::capture
