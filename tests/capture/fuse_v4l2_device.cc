// The low-level libfuse API, not the high-level one: the file is one fixed inode, and the two things
// this server exists for need the inode and the session directly — invalidating the page cache of
// a buffer's range (fuse_lowlevel_notify_inval_inode) and waking pollers (fuse_lowlevel_notify_poll)
// — while the high-level API's path lookup and file tables would add nothing.
//
// How the V4L2 calls map onto FUSE (verified on Linux 6.18, libfuse 3.14):
// - open/release: FakeUvcDevice::Open/Close; the FUSE file handle is the fake's fd.
// - ioctl: FUSE on a regular file (not CUSE) only allows "restricted" ioctls: the kernel copies
//   _IOC_SIZE(cmd) bytes in when the cmd has _IOC_WRITE and back out when it has _IOC_READ. Every
//   V4L2 ioctl the camera code uses is _IOR/_IOW/_IOWR of a flat struct (single-planar MMAP
//   buffers carry m.offset, no user pointers), so restricted is enough.
// - mmap: a MAP_SHARED mapping of a FUSE file is backed by the page cache, whose pages are filled
//   by FUSE reads. So a read at a buffer's m.offset serves that V4L2 buffer's bytes (taken from the
//   fake through its own Mmap, as a driver's buffers would be). The page cache keeps whatever
//   was read, though, including read-ahead of buffers the fake was still filling: before replying
//   to DQBUF the buffer's range is invalidated (which also zaps it from every mapping), so the
//   client's next access faults in the new frame (well under a millisecond a frame). direct_io would
//   not help: for shared mappings the kernel still goes through the page cache even with
//   FUSE_DIRECT_IO_ALLOW_MMAP (and libfuse 3.14 cannot negotiate that flag anyway).
// - poll: the fake's Poll with timeout 0 answers; when the caller will wait (libfuse passes a poll
//   handle), a waker thread waits in the fake's Poll (which is what moves a SimulatedClock to the
//   next frame, or sleeps on a RealClock) and notifies the handle when the fd becomes ready.

#define FUSE_USE_VERSION 312
#include "tests/capture/fuse_v4l2_device.h"

#include <fcntl.h>
#include <fuse3/fuse_lowlevel.h>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace hanimcap::fuse_v4l2 {
namespace {

constexpr fuse_ino_t kFileIno = 2;  // FUSE_ROOT_ID (1) is the folder
constexpr const char* kFileName = "video0";
// Reads past the file size are not served (a fault there is SIGBUS), and the buffers' offsets are
// the fake's business: the file is simply larger than any buffer layout.
constexpr off_t kFileSize = off_t{1} << 40;
// Attributes never change, so the kernel may keep them for good.
constexpr double kAttrTimeout = 1e6;
// How long the waker waits in one fake Poll before looking at new pollers or Stop() again.
constexpr int kWakerSliceMs = 50;

}  // namespace

struct FuseV4L2Device::Server {
  Server(capture::FakeUvcConfig config, capture::FakeClock& clock)
      : device_path(config.path), device(std::move(config), clock) {}

  std::string device_path;  // what the fake's Open wants
  capture::FakeUvcDevice device;
  std::string mountpoint;
  fuse_session* session = nullptr;
  std::thread loop, waker;

  std::mutex mutex;
  std::condition_variable wake;
  bool stopping = false;
  std::map<off_t, size_t> buffers;  // m.offset -> length, as QUERYBUF reported them
  struct Poller {
    int fd;
    fuse_pollhandle* handle;
  };
  std::vector<Poller> pollers;  // waiting for their fd to become ready

  static Server& Of(fuse_req_t req) { return *static_cast<Server*>(fuse_req_userdata(req)); }

  static void Attr(fuse_ino_t ino, struct stat* st) {
    *st = {};
    st->st_ino = ino;
    if (ino == FUSE_ROOT_ID) {
      st->st_mode = S_IFDIR | 0755;
      st->st_nlink = 2;
    } else {
      st->st_mode = S_IFREG | 0666;
      st->st_nlink = 1;
      st->st_size = kFileSize;
    }
  }

  static void Lookup(fuse_req_t req, fuse_ino_t parent, const char* name) {
    if (parent != FUSE_ROOT_ID || std::strcmp(name, kFileName) != 0) {
      fuse_reply_err(req, ENOENT);
      return;
    }
    fuse_entry_param e{};
    e.ino = kFileIno;
    e.attr_timeout = e.entry_timeout = kAttrTimeout;
    Attr(kFileIno, &e.attr);
    fuse_reply_entry(req, &e);
  }

  static void Getattr(fuse_req_t req, fuse_ino_t ino, fuse_file_info*) {
    struct stat st;
    Attr(ino, &st);
    fuse_reply_attr(req, &st, kAttrTimeout);
  }

  static void Open(fuse_req_t req, fuse_ino_t ino, fuse_file_info* fi) {
    if (ino != kFileIno) {
      fuse_reply_err(req, EISDIR);
      return;
    }
    Server& s = Of(req);
    const int fd = s.device.Open(s.device_path.c_str(), fi->flags & (O_ACCMODE | O_NONBLOCK));
    if (fd < 0) {
      fuse_reply_err(req, errno);
      return;
    }
    fi->fh = static_cast<uint64_t>(fd);
    // No keep_cache: every open starts from an empty page cache, as a new buffer set would.
    fuse_reply_open(req, fi);
  }

  static void Release(fuse_req_t req, fuse_ino_t, fuse_file_info* fi) {
    Server& s = Of(req);
    const int fd = static_cast<int>(fi->fh);
    {
      std::lock_guard lock(s.mutex);
      std::erase_if(s.pollers, [&](const Poller& p) {
        if (p.fd != fd) return false;
        fuse_pollhandle_destroy(p.handle);
        return true;
      });
    }
    s.device.Close(fd);
    fuse_reply_err(req, 0);
  }

  static void Ioctl(fuse_req_t req, fuse_ino_t, unsigned int cmd, void*, fuse_file_info* fi, unsigned flags,
                    const void* in, size_t in_size, size_t out_size) {
    if (flags & FUSE_IOCTL_COMPAT) {  // a 32-bit caller: struct layouts differ
      fuse_reply_err(req, ENOSYS);
      return;
    }
    Server& s = Of(req);
    const int fd = static_cast<int>(fi->fh);
    std::vector<uint8_t> arg(std::max(in_size, out_size));
    if (in_size > 0) std::memcpy(arg.data(), in, in_size);
    const int r = s.device.Ioctl(fd, cmd, arg.empty() ? nullptr : arg.data());
    if (r < 0) {
      fuse_reply_err(req, errno);
      return;
    }
    if (cmd == VIDIOC_REQBUFS) {
      std::lock_guard lock(s.mutex);
      s.buffers.clear();
    } else if (cmd == VIDIOC_QUERYBUF || cmd == VIDIOC_DQBUF) {
      v4l2_buffer b;
      std::memcpy(&b, arg.data(), sizeof b);
      if (b.memory == V4L2_MEMORY_MMAP) {
        if (cmd == VIDIOC_QUERYBUF) {
          std::lock_guard lock(s.mutex);
          s.buffers[b.m.offset] = b.length;
        } else {
          // The frame is in the buffer now and stays until QBUF: drop the cached pages before the
          // caller can look, so its mapping faults the new bytes in.
          fuse_lowlevel_notify_inval_inode(s.session, kFileIno, b.m.offset, b.length);
        }
      }
    }
    fuse_reply_ioctl(req, r, arg.empty() ? nullptr : arg.data(), out_size);
  }

  // Stop()'s way to end the loop: a worker that finds the session exited after reading a request
  // drops it unanswered (libfuse 3.14), which would hang the caller for good (a request already
  // read cannot be interrupted). So exit is flagged here, after the reply.
  static void Statfs(fuse_req_t req, fuse_ino_t) {
    Server& s = Of(req);
    struct statvfs st {};
    st.f_bsize = st.f_frsize = 4096;
    st.f_namemax = 255;
    fuse_reply_statfs(req, &st);
    std::lock_guard lock(s.mutex);
    if (s.stopping) fuse_session_exit(s.session);
  }

  // Page cache fills for mappings. A read may cross buffers or fall between them (zeros there).
  static void Read(fuse_req_t req, fuse_ino_t, size_t size, off_t off, fuse_file_info* fi) {
    Server& s = Of(req);
    std::vector<std::pair<off_t, size_t>> overlapping;
    {
      std::lock_guard lock(s.mutex);
      auto it = s.buffers.upper_bound(off);
      if (it != s.buffers.begin()) --it;
      for (; it != s.buffers.end() && it->first < off + static_cast<off_t>(size); ++it)
        if (it->first + static_cast<off_t>(it->second) > off) overlapping.push_back(*it);
    }
    std::vector<char> out(size, 0);
    for (const auto& [offset, length] : overlapping) {
      void* p = s.device.Mmap(length, PROT_READ, MAP_SHARED, static_cast<int>(fi->fh), offset);
      if (p == MAP_FAILED) {
        fuse_reply_err(req, errno);
        return;
      }
      const off_t from = std::max(off, offset);
      const off_t to = std::min(off + static_cast<off_t>(size), offset + static_cast<off_t>(length));
      std::memcpy(out.data() + (from - off), static_cast<const char*>(p) + (from - offset), to - from);
      s.device.Munmap(p, length);
    }
    fuse_reply_buf(req, out.data(), out.size());
  }

  static void Poll(fuse_req_t req, fuse_ino_t, fuse_file_info* fi, fuse_pollhandle* handle) {
    Server& s = Of(req);
    const int fd = static_cast<int>(fi->fh);
    pollfd p{fd, static_cast<short>(fi->poll_events ? fi->poll_events : POLLIN | POLLRDNORM), 0};
    if (s.device.Poll(&p, 1, 0) < 0) p.revents = POLLERR;
    if (handle) {
      std::lock_guard lock(s.mutex);
      if (p.revents == 0 && !s.stopping) {
        s.pollers.push_back({fd, handle});
        s.wake.notify_one();
      } else {
        fuse_pollhandle_destroy(handle);
      }
    }
    fuse_reply_poll(req, p.revents);
  }

  // Waits in the fake for the fds someone polls on, and wakes them.
  void Waker() {
    std::unique_lock lock(mutex);
    while (true) {
      wake.wait(lock, [&] { return stopping || !pollers.empty(); });
      if (stopping) return;
      std::vector<pollfd> fds;
      for (const Poller& p : pollers)
        if (std::none_of(fds.begin(), fds.end(), [&](const pollfd& f) { return f.fd == p.fd; }))
          fds.push_back({p.fd, POLLIN | POLLRDNORM, 0});
      lock.unlock();
      if (device.Poll(fds.data(), fds.size(), kWakerSliceMs) < 0)
        for (pollfd& f : fds) f.revents = POLLERR;
      lock.lock();
      std::erase_if(pollers, [&](const Poller& p) {
        auto f = std::find_if(fds.begin(), fds.end(), [&](const pollfd& f) { return f.fd == p.fd; });
        if (f == fds.end() || f->revents == 0) return false;
        fuse_lowlevel_notify_poll(p.handle);
        fuse_pollhandle_destroy(p.handle);
        return true;
      });
    }
  }
};

FuseV4L2Device::FuseV4L2Device() = default;
FuseV4L2Device::~FuseV4L2Device() { Stop(); }

void FuseV4L2Device::Start(const std::string& mountpoint, capture::FakeUvcConfig config, capture::FakeClock& clock) {
  if (server_) throw std::logic_error("FuseV4L2Device::Start: already started at " + server_->mountpoint);
  if (::access("/dev/fuse", R_OK | W_OK) != 0)
    throw FuseUnavailable("/dev/fuse: " + std::string(std::strerror(errno)) + " (no FUSE in this kernel or container)");
  auto server = std::make_unique<Server>(std::move(config), clock);
  server->mountpoint = mountpoint;

  fuse_lowlevel_ops ops{};
  ops.lookup = Server::Lookup;
  ops.getattr = Server::Getattr;
  ops.open = Server::Open;
  ops.release = Server::Release;
  ops.read = Server::Read;
  ops.ioctl = Server::Ioctl;
  ops.poll = Server::Poll;
  ops.statfs = Server::Statfs;
  const char* argv[] = {"hanimcap-fake-uvc", "-o", "fsname=hanimcap-fake-uvc"};
  fuse_args args = FUSE_ARGS_INIT(3, const_cast<char**>(argv));
  server->session = fuse_session_new(&args, &ops, sizeof ops, server.get());
  fuse_opt_free_args(&args);  // the session keeps what it needs
  if (!server->session) throw std::runtime_error("FuseV4L2Device: fuse_session_new failed (see stderr)");
  if (fuse_session_mount(server->session, mountpoint.c_str()) != 0) {
    fuse_session_destroy(server->session);
    throw FuseUnavailable("cannot mount FUSE at " + mountpoint +
                          (::geteuid() == 0 ? " (see stderr; a container may lack CAP_SYS_ADMIN)"
                                            : " (not root, and fusermount3 did not do it; see stderr)"));
  }
  Server* s = server.get();
  s->loop = std::thread([s] {
    fuse_loop_config* cfg = fuse_loop_cfg_create();
    fuse_session_loop_mt(s->session, cfg);
    fuse_loop_cfg_destroy(cfg);
  });
  s->waker = std::thread([s] { s->Waker(); });
  server_ = std::move(server);
}

void FuseV4L2Device::Stop() {
  if (!server_) return;
  Server& s = *server_;
  {
    std::lock_guard lock(s.mutex);
    s.stopping = true;
    for (const Server::Poller& p : s.pollers) fuse_pollhandle_destroy(p.handle);
    s.pollers.clear();
  }
  s.wake.notify_one();
  s.waker.join();
  // The loop's workers block reading /dev/fuse: a request has to come in for one of them to see
  // the exit and end the loop (libfuse cancels the rest). statfs is one nothing caches, and it
  // works even while a test that failed half-way still holds the file open.
  struct statvfs st;
  if (::statvfs(s.mountpoint.c_str(), &st) != 0) fuse_session_exit(s.session);  // already unmounted
  s.loop.join();
  fuse_session_unmount(s.session);
  fuse_session_destroy(s.session);
  server_.reset();
}

std::string FuseV4L2Device::path() const {
  if (!server_) throw std::logic_error("FuseV4L2Device::path: not started");
  return server_->mountpoint + "/" + kFileName;
}

capture::FakeUvcDevice& FuseV4L2Device::device() {
  if (!server_) throw std::logic_error("FuseV4L2Device::device: not started");
  return server_->device;
}

}  // namespace hanimcap::fuse_v4l2
