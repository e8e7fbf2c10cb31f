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
#include <memory>

#include "capture/fake_clock.h"
#include "capture/fake_uvc_config.h"
#include "capture/v4l2_syscalls.h"
// Not needed here, but where the fake's callers have always found its configurations and device
// names.
#include "capture/fake_device_name.h"
#include "capture/fake_frame_content.h"

namespace hanimcap::capture {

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
