// A FakeUvcDevice mounted as a file through FUSE, so that tests drive it with the real system
// calls (open, ioctl, mmap, poll, close: capture::RealV4L2Syscalls()) instead of calling the fake
// directly. What the kernel does between the camera code and a driver — copying ioctl structs in and
// out, the page cache behind a MAP_SHARED mapping, poll wait queues, errno — then really happens.
//
// Test infrastructure only: the server runs on threads of the test process. Serving our own page
// faults, ioctls and polls works (the kernel drops the faulting process's mmap lock while a FUSE
// read is pending). The one trap: a test process killed (SIGKILL, a timeout) while it has the file
// open cannot finish exiting, since closing the file waits for a server that died with it; abort
// the connection (mount -t fusectl none /sys/fs/fuse/connections; echo 1 > .../N/abort).
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "capture/fake_uvc_device.h"

namespace hanimcap::fuse_v4l2 {

// FUSE cannot be mounted here (no /dev/fuse, not permitted): a test skips, giving what().
struct FuseUnavailable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class FuseV4L2Device {
 public:
  FuseV4L2Device();
  ~FuseV4L2Device();  // Stop()
  FuseV4L2Device(const FuseV4L2Device&) = delete;
  FuseV4L2Device& operator=(const FuseV4L2Device&) = delete;

  // Mounts a filesystem holding one file, video0, at `mountpoint` (an empty folder) and serves it
  // from a FakeUvcDevice built from `config` and `clock` (the clock must outlive the mount).
  // Throws FuseUnavailable when FUSE cannot be mounted, std::runtime_error for other failures.
  void Start(const std::string& mountpoint, capture::FakeUvcConfig config, capture::FakeClock& clock);
  // Unmounts. Files still open on the mount fail with ENOTCONN afterwards; their mappings keep the
  // pages they had.
  void Stop();

  // <mountpoint>/video0, the device file to open.
  std::string path() const;
  // The fake behind the file (for Unplug(), stats(), control()).
  capture::FakeUvcDevice& device();

 private:
  struct Server;
  std::unique_ptr<Server> server_;
};

}  // namespace hanimcap::fuse_v4l2
