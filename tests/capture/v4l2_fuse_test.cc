// The V4L2 code path with the real system calls: a FakeUvcDevice served as a file over FUSE
// (tests/capture/fuse_v4l2_device.h), driven through capture::RealV4L2Syscalls(). Skipped where
// FUSE cannot be mounted (no /dev/fuse, no permission).
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "capture/fake_uvc_device.h"
#include "capture/v4l2_camera.h"
#include "capture/v4l2_syscalls.h"
#include "tests/capture/fuse_v4l2_device.h"
#include "tests/test_util.h"

namespace hanimcap {
namespace {

using capture::RealV4L2Syscalls;
using capture::V4L2Syscalls;

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr int kFps = 30;
constexpr int64_t kPeriodNs = 1'000'000'000 / kFps;
constexpr int kBuffers = 4;

// A JPEG-shaped payload (SOI ... EOI) whose every byte depends on the frame, and whose size varies
// from 20 kB to 170 kB, so frames span several pages and read-ahead windows differently.
std::vector<uint8_t> Content(uint32_t, int, int, uint64_t seq) {
  std::vector<uint8_t> b(20'000 + (seq * 7919) % 150'000);
  for (size_t i = 0; i < b.size(); ++i) b[i] = static_cast<uint8_t>((i * 7 + seq * 13) % 251);
  b[0] = 0xff, b[1] = 0xd8, b[b.size() - 2] = 0xff, b[b.size() - 1] = 0xd9;
  return b;
}

// Closes the fd and unmaps on every way out of a test, so that Stop() never races an open file.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) RealV4L2Syscalls().Close(fd);
  }
};
struct Mapping {
  void* p = MAP_FAILED;
  size_t length = 0;
  ~Mapping() {
    if (p != MAP_FAILED) RealV4L2Syscalls().Munmap(p, length);
  }
};

class V4L2FuseTest : public test_util::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    const auto mnt = dir_ / "mnt";
    std::filesystem::create_directory(mnt);
    capture::FakeUvcConfig config = capture::DefaultFakeConfig();
    config.content = Content;
    try {
      fuse_.Start(mnt.string(), config, clock_);
    } catch (const fuse_v4l2::FuseUnavailable& e) {
      GTEST_SKIP() << "FUSE not available: " << e.what();
    }
  }
  void TearDown() override {
    fuse_.Stop();  // before the folder (the mount point in it) is removed
    TempDirTest::TearDown();
  }

  // Opens, sets MJPEG 640x480 at 30 fps, maps kBuffers buffers, queues them and streams.
  void StartStreaming(Fd& fd, std::vector<Mapping>& maps) {
    V4L2Syscalls& sys = RealV4L2Syscalls();
    fd.fd = sys.Open(fuse_.path().c_str(), O_RDWR | O_NONBLOCK);
    ASSERT_GE(fd.fd, 0) << std::strerror(errno);
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.pixelformat = V4L2_PIX_FMT_MJPEG;
    fmt.fmt.pix.width = kWidth;
    fmt.fmt.pix.height = kHeight;
    ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_S_FMT, &fmt), 0) << std::strerror(errno);
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe = {1, kFps};
    ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_S_PARM, &parm), 0) << std::strerror(errno);
    EXPECT_EQ(parm.parm.capture.timeperframe.numerator, 1u);
    EXPECT_EQ(parm.parm.capture.timeperframe.denominator, static_cast<uint32_t>(kFps));

    v4l2_requestbuffers req{};
    req.count = kBuffers;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_REQBUFS, &req), 0) << std::strerror(errno);
    ASSERT_EQ(req.count, static_cast<uint32_t>(kBuffers));
    maps.resize(kBuffers);
    for (int i = 0; i < kBuffers; ++i) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_QUERYBUF, &b), 0) << std::strerror(errno);
      ASSERT_GE(b.length, fmt.fmt.pix.sizeimage);
      maps[i].p = sys.Mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd.fd, b.m.offset);
      ASSERT_NE(maps[i].p, MAP_FAILED) << std::strerror(errno);
      maps[i].length = b.length;
      ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_QBUF, &b), 0) << std::strerror(errno);
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_STREAMON, &type), 0) << std::strerror(errno);
  }

  capture::SimulatedClock clock_;
  fuse_v4l2::FuseV4L2Device fuse_;
};

TEST_F(V4L2FuseTest, QuerycapAndFormatThroughTheKernel) {
  V4L2Syscalls& sys = RealV4L2Syscalls();
  Fd fd{sys.Open(fuse_.path().c_str(), O_RDWR | O_NONBLOCK)};
  ASSERT_GE(fd.fd, 0) << std::strerror(errno);

  v4l2_capability cap{};
  ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_QUERYCAP, &cap), 0) << std::strerror(errno);
  const capture::FakeUvcConfig config = capture::DefaultFakeConfig();
  EXPECT_STREQ(reinterpret_cast<const char*>(cap.card), config.card.c_str());
  EXPECT_STREQ(reinterpret_cast<const char*>(cap.bus_info), config.bus_info.c_str());
  EXPECT_TRUE(cap.device_caps & V4L2_CAP_VIDEO_CAPTURE);
  EXPECT_TRUE(cap.device_caps & V4L2_CAP_STREAMING);

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.pixelformat = V4L2_PIX_FMT_YUYV;
  fmt.fmt.pix.width = kWidth;
  fmt.fmt.pix.height = kHeight;
  ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_S_FMT, &fmt), 0) << std::strerror(errno);
  v4l2_format got{};
  got.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_G_FMT, &got), 0) << std::strerror(errno);
  EXPECT_EQ(got.fmt.pix.pixelformat, static_cast<uint32_t>(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(got.fmt.pix.width, static_cast<uint32_t>(kWidth));
  EXPECT_EQ(got.fmt.pix.height, static_cast<uint32_t>(kHeight));
  EXPECT_EQ(got.fmt.pix.sizeimage, static_cast<uint32_t>(kWidth * kHeight * 2));

  // An ioctl the device does not know comes back as the driver's errno, through the kernel.
  EXPECT_EQ(sys.Ioctl(fd.fd, _IOWR('V', 200, int), &got), -1);
  EXPECT_EQ(errno, ENOTTY);
}

// Poll, dequeue until EAGAIN, requeue: sequence numbers, timestamps and bytes as the fake made them,
// seen through a MAP_SHARED mapping of the FUSE file (and from a forked process's own mapping).
TEST_F(V4L2FuseTest, StreamsFramesThroughMmapAndPoll) {
  V4L2Syscalls& sys = RealV4L2Syscalls();
  Fd fd;
  std::vector<Mapping> maps;
  ASSERT_NO_FATAL_FAILURE(StartStreaming(fd, maps));

  constexpr int kFrames = 24;
  std::vector<uint32_t> seqs;
  std::vector<int64_t> stamps;
  int polls = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (seqs.size() < kFrames) {
    pollfd p{fd.fd, POLLIN, 0};
    ASSERT_EQ(sys.Poll(&p, 1, 2000), 1) << "no frame within 2 s";
    ASSERT_EQ(p.revents & (POLLIN | POLLERR), POLLIN);
    ++polls;
    while (true) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      if (sys.Ioctl(fd.fd, VIDIOC_DQBUF, &b) != 0) {
        ASSERT_EQ(errno, EAGAIN) << std::strerror(errno);
        break;
      }
      ASSERT_LT(b.index, static_cast<uint32_t>(kBuffers));
      const std::vector<uint8_t> want = Content(V4L2_PIX_FMT_MJPEG, kWidth, kHeight, b.sequence);
      ASSERT_EQ(b.bytesused, want.size()) << "seq " << b.sequence;
      ASSERT_EQ(std::memcmp(maps[b.index].p, want.data(), want.size()), 0) << "stale mapping at seq " << b.sequence;
      EXPECT_FALSE(b.flags & V4L2_BUF_FLAG_ERROR);
      EXPECT_EQ(b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK, static_cast<uint32_t>(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC));
      seqs.push_back(b.sequence);
      stamps.push_back(b.timestamp.tv_sec * 1'000'000'000LL + b.timestamp.tv_usec * 1000LL);
      // The frame could only be dequeued latency_ns after its exposure started.
      EXPECT_LE(stamps.back() + capture::FakeTiming{}.latency_ns, clock_.Now() + 1000);

      if (seqs.size() == kFrames / 2) {  // another process's mapping sees the same page cache
        const pid_t pid = ::fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
          void* q = ::mmap(nullptr, maps[b.index].length, PROT_READ, MAP_SHARED, fd.fd, b.m.offset);
          ::_exit(q != MAP_FAILED && std::memcmp(q, want.data(), want.size()) == 0 ? 0 : 1);
        }
        int status = 0;
        ASSERT_EQ(::waitpid(pid, &status, 0), pid);
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the child's mapping differs";
      }
      ASSERT_EQ(sys.Ioctl(fd.fd, VIDIOC_QBUF, &b), 0) << std::strerror(errno);
    }
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d frames (%d polls) through FUSE in %.1f ms: %.2f ms a frame\n", kFrames, polls, ms, ms / kFrames);

  // Every frame the simulated sensor made was delivered (the consumer never fell behind), one
  // frame period apart; timeval keeps microseconds, so a step is the period to within 1 us.
  for (size_t i = 0; i < seqs.size(); ++i) {
    EXPECT_EQ(seqs[i], seqs[0] + i);
    if (i > 0) {
      EXPECT_NEAR(stamps[i] - stamps[i - 1], kPeriodNs, 1000) << "frame " << i;
    }
  }
  EXPECT_EQ(fuse_.device().stats().delivered, static_cast<uint64_t>(kFrames));
  EXPECT_EQ(fuse_.device().stats().dropped_no_buffer, 0u);
}

// Unplugged mid-stream: a poller blocked with no buffer queued wakes with POLLHUP, and every call
// fails with ENODEV, as uvcvideo's do.
TEST_F(V4L2FuseTest, UnplugMidStreamGivesEnodev) {
  V4L2Syscalls& sys = RealV4L2Syscalls();
  Fd fd;
  std::vector<Mapping> maps;
  ASSERT_NO_FATAL_FAILURE(StartStreaming(fd, maps));

  // Take every buffer, so nothing more can become ready before the unplug.
  std::vector<v4l2_buffer> held;
  while (held.size() < kBuffers) {
    pollfd p{fd.fd, POLLIN, 0};
    ASSERT_EQ(sys.Poll(&p, 1, 2000), 1);
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    while (sys.Ioctl(fd.fd, VIDIOC_DQBUF, &b) == 0) held.push_back(b);
    ASSERT_EQ(errno, EAGAIN);
  }

  constexpr int kUnplugAfterMs = 100;
  std::thread unplug([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(kUnplugAfterMs));
    fuse_.device().Unplug();
  });
  pollfd p{fd.fd, POLLIN, 0};
  const auto t0 = std::chrono::steady_clock::now();
  const int r = sys.Poll(&p, 1, 3000);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  unplug.join();
  ASSERT_EQ(r, 1);
  EXPECT_EQ(p.revents & (POLLERR | POLLHUP), POLLERR | POLLHUP);
  // Woken by the waker's next look at the fake (it looks every 50 ms), not by the poll timeout.
  EXPECT_LT(ms, kUnplugAfterMs + 500) << "blocked poll woke " << ms << " ms after it started";

  EXPECT_EQ(sys.Ioctl(fd.fd, VIDIOC_QBUF, &held[0]), -1);
  EXPECT_EQ(errno, ENODEV);
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  EXPECT_EQ(sys.Ioctl(fd.fd, VIDIOC_DQBUF, &b), -1);
  EXPECT_EQ(errno, ENODEV);
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  EXPECT_EQ(sys.Ioctl(fd.fd, VIDIOC_STREAMOFF, &type), -1);
  EXPECT_EQ(errno, ENODEV);
}

// Our camera code on real system calls: V4L2Camera negotiates, maps and streams the FUSE file.
TEST_F(V4L2FuseTest, V4L2CameraStreamsThroughTheKernel) {
  capture::V4L2CameraOptions options;
  options.formats = {capture::PixelFormat::kMjpeg};
  options.width = kWidth;
  options.height = kHeight;
  options.fps = kFps;
  capture::V4L2Camera camera(RealV4L2Syscalls(), fuse_.path(), options);
  EXPECT_EQ(camera.granted().fourcc, static_cast<uint32_t>(V4L2_PIX_FMT_MJPEG));
  EXPECT_EQ(camera.granted().width, kWidth);
  EXPECT_EQ(camera.granted().height, kHeight);
  EXPECT_EQ(camera.granted().fps, kFps);

  constexpr int kFrames = 30;
  std::optional<capture::Frame> first;
  int64_t prev_t = 0;
  for (int i = 0; i < kFrames; ++i) {
    std::optional<capture::Frame> f = camera.Next();
    ASSERT_TRUE(f) << camera.error();
    if (!first) first = f;
    EXPECT_EQ(f->seq, first->seq + i);
    EXPECT_EQ(f->data, Content(V4L2_PIX_FMT_MJPEG, kWidth, kHeight, f->seq)) << "frame " << i;
    if (i > 0) {
      EXPECT_NEAR(f->t_ns - prev_t, kPeriodNs, 1000) << "frame " << i;  // timeval: 1 us steps
    }
    prev_t = f->t_ns;
  }
  EXPECT_EQ(camera.stats().frames, static_cast<uint64_t>(kFrames));
  EXPECT_EQ(camera.stats().dropped, 0u);
}

}  // namespace
}  // namespace hanimcap
