// The system calls a V4L2 camera is driven by, behind one small interface, so that the camera code
// runs unchanged on a real device (RealV4L2Syscalls) and on an in-process fake UVC device
// (capture/fake_uvc_device.h) in tests and benchmarks. Every call has the system call's contract:
// -1 (MAP_FAILED for Mmap) with errno set on failure.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <cstdint>

namespace hanimcap::capture {

class V4L2Syscalls {
 public:
  virtual ~V4L2Syscalls();
  virtual int Open(const char* path, int flags) = 0;
  virtual int Close(int fd) = 0;
  virtual int Ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* Mmap(size_t length, int prot, int flags, int fd, off_t offset) = 0;
  virtual int Munmap(void* addr, size_t length) = 0;
  virtual int Poll(pollfd* fds, nfds_t nfds, int timeout_ms) = 0;
  // The host's CLOCK_MONOTONIC in ns, the clock V4L2 stamps buffers by (a fake device's clock:
  // simulated in tests).
  virtual int64_t MonotonicNs() = 0;
};

// The real system calls (ioctl retried on EINTR, as every V4L2 program must).
V4L2Syscalls& RealV4L2Syscalls();

}  // namespace hanimcap::capture
