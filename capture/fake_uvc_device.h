// An in-process fake USB (UVC) webcam behind V4L2Syscalls, faithful to the V4L2 API as the uvcvideo
// driver implements it, so that capture code is tested without a camera: formats, frame sizes and
// intervals to enumerate and negotiate (the driver picks the nearest it has and says so), the mocap
// controls with ranges and clamping, the MMAP buffer queue (REQBUFS, QUERYBUF, mmap, QBUF, DQBUF,
// STREAMON/OFF, non-blocking EAGAIN, poll), CLOCK_MONOTONIC timestamps with drift and jitter, and the
// faults real cameras show: dropped frames (sequence gaps), error-flagged buffers, truncated JPEG,
// unplug (ENODEV), a device busy elsewhere (EBUSY), no USB bandwidth (ENOSPC on STREAMON), and a
// consumer too slow to return buffers (the driver then drops frames, as a real one does).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "capture/v4l2_syscalls.h"

namespace hanimcap::capture {

// Time as the fake device sees it. Simulated: Now() moves only when someone waits (SleepUntil jumps
// there at once), so tests are exact and fast. Real: CLOCK_MONOTONIC, and waiting really sleeps
// (benchmarks: cameras delivering at their true rate).
class FakeClock {
 public:
  virtual ~FakeClock();
  virtual int64_t Now() = 0;
  virtual void SleepUntil(int64_t t_ns) = 0;
};

class SimulatedClock : public FakeClock {
 public:
  explicit SimulatedClock(int64_t start_ns = 1'000'000'000) : now_(start_ns) {}
  int64_t Now() override;
  void SleepUntil(int64_t t_ns) override;  // never goes back
  void Advance(int64_t dt_ns);

 private:
  std::mutex mutex_;
  int64_t now_;
};

class RealClock : public FakeClock {
 public:
  int64_t Now() override;
  void SleepUntil(int64_t t_ns) override;
};

struct FakeFrameSize {
  int width = 0;
  int height = 0;
  std::vector<int> fps;  // the discrete frame intervals offered, as rates (1/fps s), highest first
};

struct FakeFormat {
  uint32_t fourcc = 0;      // V4L2_PIX_FMT_MJPEG, _YUYV or _GREY
  std::string description;  // as VIDIOC_ENUM_FMT reports it, e.g. "Motion-JPEG"
  std::vector<FakeFrameSize> sizes;
};

// A control as VIDIOC_QUERYCTRL reports it (V4L2_CTRL_TYPE_INTEGER, _BOOLEAN or _MENU).
struct FakeControl {
  uint32_t id = 0;  // V4L2_CID_*
  std::string name;
  uint32_t type = 0;
  int32_t minimum = 0;
  int32_t maximum = 0;
  int32_t step = 1;
  int32_t default_value = 0;
  std::map<int32_t, std::string> menu;  // menu controls: the valid values and their names
};

// What goes wrong, by the device's frame sequence number (every frame the sensor produced counts,
// delivered or not, as uvcvideo counts them).
struct FakeFaults {
  std::set<uint64_t> drop;      // lost on the bus: never delivered, a gap in the sequence
  std::set<uint64_t> error;     // delivered with V4L2_BUF_FLAG_ERROR (payload partly garbage)
  std::set<uint64_t> truncate;  // delivered without error flag but the JPEG cut short (no EOI)
  int64_t unplug_at = -1;       // from this frame on: unplugged, every call fails with ENODEV
  // Another program streams from it: S_FMT, S_PARM and REQBUFS fail EBUSY, and so do the ioctls
  // that need the stream (QUERYBUF, QBUF, DQBUF, STREAMON, STREAMOFF).
  bool busy = false;
  bool no_bandwidth = false;  // STREAMON fails with ENOSPC (too many cameras on one USB controller)
  // The consumer is this slow: every DQBUF costs this much time on the clock (simulated clocks:
  // it advances; real clocks: the call sleeps). With all buffers in the consumer's hands the driver
  // drops the frames that arrive (counted in FakeUvcStats::dropped_no_buffer).
  int64_t slow_consumer_ns = 0;
};

struct FakeTiming {
  // The device's clock against the host's: its frame period is 1/fps * (1 + drift_ppm 1e-6).
  double drift_ppm = 0;
  // Buffer timestamp = the frame's start of exposure on the host clock + offset + N(0, jitter).
  int64_t timestamp_offset_ns = 0;
  int64_t timestamp_jitter_ns = 0;
  // A frame can be dequeued this long after its start of exposure (exposure + readout + USB), with
  // N(0, latency_jitter) added (never below 0).
  int64_t latency_ns = 20'000'000;
  int64_t latency_jitter_ns = 0;
  uint64_t seed = 1;
  // Fakes that play back a recording of hardware-synchronised cameras must expose when it did, or
  // their frames would show the subject at other instants than their timestamps say. With an epoch
  // (>= 0, on the device's clock) streaming starts at the first multiple of the frame period after
  // it, and the content asked for is that frame's number counted from the epoch instead of its
  // sequence number: every fake given the same epoch is one synchronised rig, however far apart
  // they were started. -1: free-running, as webcams are (the content by sequence number).
  int64_t frame_epoch_ns = -1;
};

struct FakeUvcConfig {
  std::string path = "/dev/video0";  // Open() of any other path fails with ENOENT
  std::string card = "Fake UVC Camera";
  std::string bus_info = "usb-fake-1";
  std::vector<FakeFormat> formats;
  std::vector<FakeControl> controls;
  FakeFaults faults;
  FakeTiming timing;
  // Bytes of frame `seq` for the format in use (MJPEG: a JPEG; YUYV: width*height*2; GREY:
  // width*height). More than the buffer holds (sizeimage) is cut and flagged V4L2_BUF_FLAG_ERROR,
  // as uvcvideo does. Empty: a generated test pattern (a checkerboard over a ramp; MJPEG frames
  // carry "hanimcap fake seq=N" in a COM segment after SOI, raw frames the sequence number in their
  // first 8 bytes, little-endian).
  std::function<std::vector<uint8_t>(uint32_t fourcc, int width, int height, uint64_t seq)> content;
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

// Device names the command line accepts for fakes, so that `hanimcap record` and `live` run on
// fake cameras too:
//   fake:pattern[,key=value...]           DefaultFakeConfig's test pattern
//   fake:SESSION@CAMERA[,key=value...]    FakeConfigFromSession
// keys: clock=real|sim (default real), drop=S1:S2:..., error=..., truncate=... (sequence numbers),
// unplug_at=N, busy, no_bandwidth, slow_consumer_ms=X, drift_ppm=X, jitter_us=X (timestamp),
// offset_ms=X (timestamp), latency_ms=X, seed=N.
bool IsFakeDeviceName(const std::string& device);  // starts with "fake:"
struct FakeDeviceSpec {
  FakeUvcConfig config;  // config.path = the whole name
  bool simulated_clock = false;
  // SESSION@CAMERA: a recording of synchronised cameras, to be given a frame epoch shared by every
  // such fake (FakeTiming::frame_epoch_ns).
  bool plays_recording = false;
};
// Throws std::invalid_argument naming the bad part and the keys there are.
FakeDeviceSpec ParseFakeDeviceName(const std::string& device);

struct FakeUvcStats {
  uint64_t produced = 0;           // frames the sensor produced while streaming
  uint64_t delivered = 0;          // dequeued by the consumer
  uint64_t dropped_injected = 0;   // FakeFaults::drop
  uint64_t dropped_no_buffer = 0;  // no queued buffer when the frame arrived: the consumer's fault
  uint64_t error_frames = 0;
  uint64_t truncated_frames = 0;
  // CPU time the simulated driver spent filling buffers (making and copying the frames) on the
  // threads that called in: what a real driver does in the kernel, to be taken off a consumer's
  // measured CPU time.
  double driver_cpu_seconds = 0;
};

// As uvcvideo and videobuf2 do: the fd that first sets the format or rate or asks for buffers owns
// the stream (other fds: EBUSY) until it frees the buffers or closes; REQBUFS(0) with buffers still
// mapped succeeds (vb2 since Linux 5.0 orphans them: the memory stays valid until unmapped; only
// streaming makes it EBUSY).
class FakeUvcDevice : public V4L2Syscalls {
 public:
  // `clock` is shared by the devices of one test or benchmark; it must outlive the device.
  FakeUvcDevice(FakeUvcConfig config, FakeClock& clock);
  ~FakeUvcDevice() override;
  FakeUvcDevice(const FakeUvcDevice&) = delete;
  FakeUvcDevice& operator=(const FakeUvcDevice&) = delete;

  int Open(const char* path, int flags) override;  // O_NONBLOCK honoured; several opens allowed
  int Close(int fd) override;
  int Ioctl(int fd, unsigned long request, void* arg) override;
  void* Mmap(size_t length, int prot, int flags, int fd, off_t offset) override;
  int Munmap(void* addr, size_t length) override;  // EINVAL for an address Mmap did not return
  // POLLIN | POLLRDNORM when a buffer can be dequeued; POLLERR when not streaming; POLLERR | POLLHUP
  // once unplugged. Waits on the clock for the next frame up to the timeout.
  int Poll(pollfd* fds, nfds_t nfds, int timeout_ms) override;
  int64_t MonotonicNs() override { return clock_.Now(); }

  // Unplugs now (as FakeFaults::unplug_at), from any thread.
  void Unplug();
  FakeUvcStats stats() const;  // as of the last call (frames are accounted for when a call is made)
  // The control's current value (for tests to compare with what the camera code read back).
  int32_t control(uint32_t id) const;

 private:
  struct State;
  FakeClock& clock_;
  std::unique_ptr<State> state_;
};

}  // namespace hanimcap::capture
