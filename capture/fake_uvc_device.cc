#include "capture/fake_uvc_device.h"

#include <fcntl.h>
#include <linux/version.h>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "capture/fourcc.h"
#include "util/cpu_time.h"

namespace hanimcap::capture {
namespace {

constexpr uint32_t kCapture = V4L2_BUF_TYPE_VIDEO_CAPTURE;
// uvcvideo stamps buffers on CLOCK_MONOTONIC at the start of exposure (from the UVC SOF clock).
constexpr uint32_t kTimestampFlags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
constexpr uint32_t kMinBuffers = 2;
constexpr uint32_t kMaxBuffers = 32;  // VB2_MAX_FRAME in the kernels uvcvideo runs on
// A waiter (poll, blocking DQBUF) re-checks this often, so that Unplug() or a Close() from another
// thread is seen soon even at low frame rates on a RealClock.
constexpr int64_t kMaxSleepNs = 20'000'000;
constexpr int64_t kForever = std::numeric_limits<int64_t>::max();

size_t PageSize() {
  static const size_t size = static_cast<size_t>(sysconf(_SC_PAGESIZE));
  return size;
}
size_t PageAlign(size_t n) { return (n + PageSize() - 1) / PageSize() * PageSize(); }

// Buffer memory, page-aligned as the kernel's. It lives on while mapped, after REQBUFS(0) or a close
// freed its buffer (vb2 since Linux 5.0 "orphans" mapped MMAP buffers instead of failing EBUSY).
struct BufferMemory {
  explicit BufferMemory(size_t n) : size(n) {
    addr = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (addr == MAP_FAILED) throw std::bad_alloc();
  }
  ~BufferMemory() { ::munmap(addr, size); }
  BufferMemory(const BufferMemory&) = delete;
  BufferMemory& operator=(const BufferMemory&) = delete;
  void* addr = nullptr;
  size_t size = 0;
  int mappings = 0;
};

enum class BufferState { kDequeued, kQueued, kDone };

struct Buffer {
  std::shared_ptr<BufferMemory> memory;
  uint32_t offset = 0;  // m.offset, the mmap cookie
  uint32_t length = 0;  // sizeimage when allocated
  BufferState state = BufferState::kDequeued;
  uint32_t bytesused = 0;
  uint32_t sequence = 0;
  bool error = false;
  timeval timestamp{};
};

// The next frame the sensor will produce.
struct PendingFrame {
  uint64_t seq = 0;
  int64_t arrival_ns = 0;    // when it can be dequeued
  int64_t timestamp_ns = 0;  // what its buffer will say
};

bool IsCompressed(uint32_t fourcc) { return fourcc == V4L2_PIX_FMT_MJPEG; }

uint32_t BytesPerLine(uint32_t fourcc, int width) {
  switch (fourcc) {
    case V4L2_PIX_FMT_YUYV:
      return 2 * width;
    case V4L2_PIX_FMT_GREY:
      return width;
    default:
      return 0;  // uvcvideo: compressed formats have no line length
  }
}

// dwMaxVideoFrameSize: what cameras typically declare for MJPEG is the YUYV frame size.
uint32_t SizeImage(uint32_t fourcc, int width, int height) {
  return fourcc == V4L2_PIX_FMT_GREY ? width * height : 2 * width * height;
}

// Into a fixed, NUL-terminated char field of a V4L2 struct (some are in packed structs).
void CopyString(void* dst, size_t capacity, const std::string& src) {
  std::memset(dst, 0, capacity);
  std::memcpy(dst, src.data(), std::min(src.size(), capacity - 1));
}

timeval ToTimeval(int64_t ns) {
  int64_t sec = ns / 1'000'000'000;
  int64_t rem = ns % 1'000'000'000;
  if (rem < 0) rem += 1'000'000'000, --sec;
  return timeval{static_cast<time_t>(sec), static_cast<suseconds_t>(rem / 1000)};
}

}  // namespace

struct FakeUvcDevice::State {
  FakeUvcConfig config;
  std::vector<size_t> control_order;  // indices into config.controls by ascending id
  mutable std::mutex mutex;

  std::map<int, int> fds;  // open fds and their open() flags
  // uvcvideo's "privileges": the file handle that first set the format or asked for buffers owns
  // the stream; other handles get EBUSY for that and for the buffer ioctls.
  int owner = -1;
  bool unplugged = false;

  size_t format = 0, size = 0;
  int fps = 0;
  std::map<uint32_t, int32_t> values;

  std::vector<Buffer> buffers;
  std::deque<size_t> queued, done;
  std::map<void*, std::shared_ptr<BufferMemory>> mappings;
  bool streaming = false;
  bool waiting_for_buffers = false;  // vb2: no QBUF since REQBUFS / STREAMOFF (poll says POLLERR)
  int64_t t0_ns = 0;
  uint64_t content_offset = 0;  // FakeTiming::frame_epoch_ns: frames from the epoch to the first
  double period_ns = 0;         // the device's, with drift
  PendingFrame next;
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  FakeUvcStats stats;
  FakeTestPattern pattern;  // the frames when config.content is empty

  const FakeFormat& fmt() const { return config.formats[format]; }
  const FakeFrameSize& frame() const { return fmt().sizes[size]; }

  const FakeControl* FindControl(uint32_t id) const {
    for (const FakeControl& c : config.controls)
      if (c.id == id) return &c;
    return nullptr;
  }

  // EBADF / ENODEV for a call that cannot go on; otherwise brings the device up to `now`.
  int Check(int fd, int64_t now) {
    if (!fds.count(fd)) return EBADF;
    CatchUp(now);
    return unplugged ? ENODEV : 0;
  }

  // uvc_acquire_privileges.
  int Acquire(int fd) {
    if (config.faults.busy || (owner != -1 && owner != fd)) return EBUSY;
    owner = fd;
    return 0;
  }
  bool Owns(int fd) const { return owner == fd; }  // uvc_has_privileges

  void DrawFrame(uint64_t seq) {
    const FakeTiming& t = config.timing;
    const int64_t exposure = t0_ns + std::llround(static_cast<double>(seq) * period_ns);
    // Both draws happen for every frame, so the sequence of jitters depends on the seed alone.
    const double latency_noise = normal(rng), timestamp_noise = normal(rng);
    const int64_t latency = std::max<int64_t>(0, t.latency_ns + std::llround(latency_noise * t.latency_jitter_ns));
    const int64_t arrival = exposure + latency;
    // USB delivers frames in order: a frame jittered ahead of its predecessor waits for it.
    next.arrival_ns = seq == 0 ? arrival : std::max(arrival, next.arrival_ns);
    next.seq = seq;
    next.timestamp_ns = exposure + t.timestamp_offset_ns + std::llround(timestamp_noise * t.timestamp_jitter_ns);
  }

  std::vector<uint8_t> FrameContent(uint64_t seq) {
    const FakeFormat& f = fmt();
    const FakeFrameSize& s = frame();
    if (config.content) return config.content(f.fourcc, s.width, s.height, seq);
    return pattern.FrameBytes(f.fourcc, s.width, s.height, seq);
  }

  void Fill(Buffer& b, uint64_t seq, int64_t timestamp_ns) {
    const double cpu0 = util::ThreadCpuSeconds();
    struct Account {
      double cpu0;
      double* total;
      ~Account() { *total += util::ThreadCpuSeconds() - cpu0; }
    } account{cpu0, &stats.driver_cpu_seconds};
    const FakeFaults& faults = config.faults;
    const std::vector<uint8_t> bytes = FrameContent(seq + content_offset);
    auto* mem = static_cast<uint8_t*>(b.memory->addr);
    const size_t n = std::min<size_t>(bytes.size(), b.length);
    std::memcpy(mem, bytes.data(), n);
    b.bytesused = static_cast<uint32_t>(n);
    // uvcvideo flags a frame larger than the buffer as an error (and keeps what fitted).
    b.error = bytes.size() > b.length;
    if (faults.error.count(seq)) {
      // Lost packets: a stretch of garbage and a missing tail.
      std::memset(mem + n / 4, 0xA5, n / 8);
      b.bytesused = static_cast<uint32_t>(n - n / 4);
      b.error = true;
    } else if (faults.truncate.count(seq)) {
      b.bytesused = static_cast<uint32_t>(n / 2);
      ++stats.truncated_frames;
    }
    if (b.error) ++stats.error_frames;
    b.sequence = static_cast<uint32_t>(seq);
    b.timestamp = ToTimeval(timestamp_ns);
    b.state = BufferState::kDone;
  }

  // The sensor's work up to `now`: every frame that has arrived fills the first queued buffer, or
  // is lost.
  void CatchUp(int64_t now) {
    while (streaming && !unplugged && next.arrival_ns <= now) {
      const uint64_t seq = next.seq;
      if (config.faults.unplug_at >= 0 && seq >= static_cast<uint64_t>(config.faults.unplug_at)) {
        unplugged = true;
        break;
      }
      ++stats.produced;
      if (config.faults.drop.count(seq)) {
        ++stats.dropped_injected;
      } else if (queued.empty()) {
        ++stats.dropped_no_buffer;
      } else {
        const size_t i = queued.front();
        queued.pop_front();
        Fill(buffers[i], seq, next.timestamp_ns);
        done.push_back(i);
      }
      DrawFrame(seq + 1);
    }
  }

  // When a waiter should look again.
  int64_t NextWake(int64_t now, int64_t deadline) const {
    int64_t wake = std::min(deadline, now + kMaxSleepNs);
    if (streaming && !unplugged) wake = std::min(wake, next.arrival_ns);
    return std::max(wake, now);
  }

  void FillFormat(v4l2_pix_format& pix, const FakeFormat& f, const FakeFrameSize& s) const {
    std::memset(&pix, 0, sizeof pix);
    pix.width = s.width;
    pix.height = s.height;
    pix.pixelformat = f.fourcc;
    pix.field = V4L2_FIELD_NONE;
    pix.bytesperline = BytesPerLine(f.fourcc, s.width);
    pix.sizeimage = SizeImage(f.fourcc, s.width, s.height);
    pix.colorspace = V4L2_COLORSPACE_SRGB;
  }

  // uvc_v4l2_try_format: the format asked for (else the first), the frame size nearest in area
  // overlap, and the current interval's nearest in that frame.
  std::pair<size_t, size_t> TryFormat(const v4l2_pix_format& pix) const {
    size_t fi = 0;
    for (size_t i = 0; i < config.formats.size(); ++i)
      if (config.formats[i].fourcc == pix.pixelformat) fi = i;
    const auto& sizes = config.formats[fi].sizes;
    size_t best = 0;
    int64_t best_d = kForever;
    for (size_t i = 0; i < sizes.size(); ++i) {
      const int64_t w = sizes[i].width, h = sizes[i].height, rw = pix.width, rh = pix.height;
      const int64_t d = w * h + rw * rh - 2 * std::min(w, rw) * std::min(h, rh);
      if (d < best_d) best_d = d, best = i;
    }
    return {fi, best};
  }

  static int NearestFps(const FakeFrameSize& s, double interval_s) {
    int best = s.fps.front();
    double best_d = std::numeric_limits<double>::infinity();
    for (int fps : s.fps) {
      const double d = std::abs(1.0 / fps - interval_s);
      if (d < best_d) best_d = d, best = fps;
    }
    return best;
  }

  void FillBuffer(v4l2_buffer& b, size_t index) const {
    const Buffer& buf = buffers[index];
    std::memset(&b, 0, sizeof b);
    b.index = static_cast<uint32_t>(index);
    b.type = kCapture;
    b.memory = V4L2_MEMORY_MMAP;
    b.m.offset = buf.offset;
    b.length = buf.length;
    b.bytesused = buf.bytesused;
    b.sequence = buf.sequence;
    b.timestamp = buf.timestamp;
    b.field = V4L2_FIELD_NONE;
    b.flags = kTimestampFlags;
    if (buf.memory->mappings > 0) b.flags |= V4L2_BUF_FLAG_MAPPED;
    if (buf.state == BufferState::kQueued) b.flags |= V4L2_BUF_FLAG_QUEUED;
    if (buf.state == BufferState::kDone) b.flags |= V4L2_BUF_FLAG_DONE | (buf.error ? V4L2_BUF_FLAG_ERROR : 0);
  }

  // vb2's queue cancel: every buffer back in the application's hands.
  void StopStreaming() {
    streaming = false;
    queued.clear();
    done.clear();
    for (Buffer& b : buffers) b.state = BufferState::kDequeued;
    waiting_for_buffers = true;
  }

  // Frees the buffers; mapped memory stays valid until unmapped.
  void FreeBuffers() {
    StopStreaming();
    buffers.clear();
  }

  int QueryCtrl(v4l2_queryctrl& q) const {
    const uint32_t next_flags = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
    const FakeControl* c = nullptr;
    if (q.id & next_flags) {
      const uint32_t after = q.id & ~next_flags;
      for (size_t i : control_order)
        if (config.controls[i].id > after) {
          c = &config.controls[i];
          break;
        }
    } else {
      c = FindControl(q.id);
    }
    if (!c) return EINVAL;
    std::memset(&q, 0, sizeof q);
    q.id = c->id;
    q.type = c->type;
    CopyString(q.name, sizeof q.name, c->name);
    q.minimum = c->minimum;
    q.maximum = c->maximum;
    q.step = c->step;
    q.default_value = c->default_value;
    // uvcvideo's master/slave mapping: the exposure time only counts in manual exposure mode.
    if (c->id == V4L2_CID_EXPOSURE_AUTO) q.flags |= V4L2_CTRL_FLAG_UPDATE;
    if (c->id == V4L2_CID_EXPOSURE_ABSOLUTE && values.count(V4L2_CID_EXPOSURE_AUTO) &&
        values.at(V4L2_CID_EXPOSURE_AUTO) != V4L2_EXPOSURE_MANUAL)
      q.flags |= V4L2_CTRL_FLAG_INACTIVE;
    return 0;
  }

  // uvc_ctrl_set: integers clamped and rounded to the step, booleans clamped, menu entries checked.
  int SetCtrl(v4l2_control& ctrl) {
    const FakeControl* c = FindControl(ctrl.id);
    if (!c) return EINVAL;
    int64_t v = ctrl.value;
    if (c->type == V4L2_CTRL_TYPE_MENU) {
      if (v < c->minimum || v > c->maximum) return ERANGE;
      if (!c->menu.count(static_cast<int32_t>(v))) return EINVAL;
    } else {
      const int64_t step = std::max(c->step, 1);
      v = std::clamp<int64_t>(v, c->minimum, c->maximum);
      v = c->minimum + (v - c->minimum + step / 2) / step * step;
      if (v > c->maximum) v -= step;
    }
    ctrl.value = static_cast<int32_t>(v);
    values[c->id] = ctrl.value;
    return 0;
  }

  // VIDIOC_QUERYCAP: uvcvideo's name, the card and bus, capture by streaming.
  int QueryCap(v4l2_capability& cap) const {
    std::memset(&cap, 0, sizeof cap);
    CopyString(cap.driver, sizeof cap.driver, "uvcvideo");
    CopyString(cap.card, sizeof cap.card, config.card);
    CopyString(cap.bus_info, sizeof cap.bus_info, config.bus_info);
    cap.version = LINUX_VERSION_CODE;
    cap.device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
    cap.capabilities = cap.device_caps | V4L2_CAP_DEVICE_CAPS;
    return 0;
  }

  // VIDIOC_ENUM_FMT: the formats in the configuration's order.
  int EnumFormat(v4l2_fmtdesc& d) const {
    if (d.type != kCapture || d.index >= config.formats.size()) return EINVAL;
    const FakeFormat& f = config.formats[d.index];
    const uint32_t index = d.index;
    std::memset(&d, 0, sizeof d);
    d.index = index;
    d.type = kCapture;
    d.flags = IsCompressed(f.fourcc) ? V4L2_FMT_FLAG_COMPRESSED : 0;
    CopyString(d.description, sizeof d.description, f.description);
    d.pixelformat = f.fourcc;
    return 0;
  }

  // VIDIOC_ENUM_FRAMESIZES: a format's discrete frame sizes.
  int EnumFrameSize(v4l2_frmsizeenum& e) const {
    for (const FakeFormat& f : config.formats) {
      if (f.fourcc != e.pixel_format) continue;
      if (e.index >= f.sizes.size()) return EINVAL;
      e.type = V4L2_FRMSIZE_TYPE_DISCRETE;
      e.discrete.width = f.sizes[e.index].width;
      e.discrete.height = f.sizes[e.index].height;
      return 0;
    }
    return EINVAL;
  }

  // VIDIOC_ENUM_FRAMEINTERVALS: a frame size's discrete intervals, 1/fps each.
  int EnumFrameInterval(v4l2_frmivalenum& e) const {
    for (const FakeFormat& f : config.formats) {
      if (f.fourcc != e.pixel_format) continue;
      for (const FakeFrameSize& s : f.sizes) {
        if (s.width != int(e.width) || s.height != int(e.height)) continue;
        if (e.index >= s.fps.size()) return EINVAL;
        e.type = V4L2_FRMIVAL_TYPE_DISCRETE;
        e.discrete.numerator = 1;
        e.discrete.denominator = s.fps[e.index];
        return 0;
      }
    }
    return EINVAL;
  }

  // VIDIOC_G_FMT: the format in use.
  int GetFormat(v4l2_format& f) const {
    if (f.type != kCapture) return EINVAL;
    FillFormat(f.fmt.pix, fmt(), frame());
    return 0;
  }

  // VIDIOC_TRY_FMT, and VIDIOC_S_FMT when `set` (which takes the stream and keeps the rate nearest
  // the current one): the nearest format the device has, written back.
  int NegotiateFormat(int fd, bool set, v4l2_format& f) {
    if (set)
      if (int err = Acquire(fd)) return err;
    if (f.type != kCapture) return EINVAL;
    const auto [fi, si] = TryFormat(f.fmt.pix);
    FillFormat(f.fmt.pix, config.formats[fi], config.formats[fi].sizes[si]);
    if (!set) return 0;
    if (!buffers.empty()) return EBUSY;
    format = fi;
    size = si;
    fps = NearestFps(frame(), 1.0 / fps);
    return 0;
  }

  // VIDIOC_G_PARM, and VIDIOC_S_PARM when `set` (which takes the stream): the frame interval, set
  // to the frame size's nearest.
  int StreamParameters(int fd, bool set, v4l2_streamparm& p) {
    if (set)
      if (int err = Acquire(fd)) return err;
    if (p.type != kCapture) return EINVAL;
    if (set) {
      if (streaming) return EBUSY;
      const v4l2_fract& t = p.parm.capture.timeperframe;
      // uvc_fraction_to_interval: a zero denominator means "as slow as there is".
      const double interval =
          t.denominator == 0 ? std::numeric_limits<double>::infinity() : double(t.numerator) / t.denominator;
      fps = NearestFps(frame(), interval);
    }
    std::memset(&p.parm, 0, sizeof p.parm);
    p.parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
    p.parm.capture.timeperframe = {1, static_cast<uint32_t>(fps)};
    return 0;
  }

  // VIDIOC_QUERYMENU: the name of one entry of a menu control.
  int QueryMenu(v4l2_querymenu& m) const {
    const FakeControl* c = FindControl(m.id);
    if (!c || c->type != V4L2_CTRL_TYPE_MENU) return EINVAL;
    if (m.index > uint32_t(std::numeric_limits<int32_t>::max())) return EINVAL;
    auto it = c->menu.find(static_cast<int32_t>(m.index));
    if (it == c->menu.end()) return EINVAL;
    CopyString(m.name, sizeof m.name, it->second);
    m.reserved = 0;
    return 0;
  }

  // VIDIOC_G_CTRL: a control's current value.
  int GetCtrl(v4l2_control& c) const {
    auto it = values.find(c.id);
    if (it == values.end()) return EINVAL;
    c.value = it->second;
    return 0;
  }

  // VIDIOC_REQBUFS: frees the buffers and allocates r.count (clamped) for the current format; 0
  // gives the stream up.
  int RequestBuffers(int fd, v4l2_requestbuffers& r) {
    if (r.type != kCapture || r.memory != V4L2_MEMORY_MMAP) return EINVAL;
    if (int err = Acquire(fd)) return err;
    if (streaming) return EBUSY;
    FreeBuffers();
    r.capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP | V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS;
    if (r.count == 0) {
      owner = -1;  // uvcvideo gives up the privileges with the buffers
      return 0;
    }
    r.count = std::clamp(r.count, kMinBuffers, kMaxBuffers);
    const uint32_t length = SizeImage(fmt().fourcc, frame().width, frame().height);
    uint32_t offset = 0;
    try {
      for (uint32_t i = 0; i < r.count; ++i) {
        Buffer b;
        b.memory = std::make_shared<BufferMemory>(PageAlign(length));
        b.offset = offset;
        b.length = length;
        buffers.push_back(std::move(b));
        offset += static_cast<uint32_t>(PageAlign(length));
      }
    } catch (const std::bad_alloc&) {
      buffers.clear();
      return ENOMEM;
    }
    return 0;
  }

  // VIDIOC_QUERYBUF, and VIDIOC_QBUF when `queue` (the buffer goes to the driver): the buffer's
  // state.
  int QueryOrQueueBuffer(int fd, bool queue, v4l2_buffer& b) {
    if (!Owns(fd)) return EBUSY;
    if (b.type != kCapture || b.index >= buffers.size()) return EINVAL;
    if (queue) {
      if (b.memory != V4L2_MEMORY_MMAP || buffers[b.index].state != BufferState::kDequeued) return EINVAL;
      buffers[b.index].state = BufferState::kQueued;
      queued.push_back(b.index);
      waiting_for_buffers = false;
    }
    FillBuffer(b, b.index);
    return 0;
  }

  // VIDIOC_DQBUF: the oldest filled buffer back to the application, or EAGAIN.
  int DequeueBuffer(int fd, v4l2_buffer& b) {
    if (!Owns(fd)) return EBUSY;
    if (b.type != kCapture || !streaming) return EINVAL;
    if (done.empty()) return EAGAIN;
    const size_t i = done.front();
    done.pop_front();
    FillBuffer(b, i);  // as vb2 does, while the buffer is still DONE
    buffers[i].state = BufferState::kDequeued;
    ++stats.delivered;
    return 0;
  }

  // VIDIOC_STREAMON: the sensor starts, its first frame one period from `now` (or on the epoch's
  // grid), the sequence and the jitters from the start.
  int StreamOn(int fd, int type, int64_t now) {
    if (!Owns(fd)) return EBUSY;
    if (type != int(kCapture)) return EINVAL;
    if (streaming) return 0;
    if (buffers.empty()) return EINVAL;
    if (config.faults.no_bandwidth) return ENOSPC;
    streaming = true;
    period_ns = 1e9 / fps * (1 + config.timing.drift_ppm * 1e-6);
    t0_ns = now + std::llround(period_ns);
    content_offset = 0;
    if (config.timing.frame_epoch_ns >= 0) {
      const int64_t k0 =
          static_cast<int64_t>(std::ceil(static_cast<double>(t0_ns - config.timing.frame_epoch_ns) / period_ns));
      content_offset = static_cast<uint64_t>(std::max<int64_t>(0, k0));
      t0_ns = config.timing.frame_epoch_ns + std::llround(static_cast<double>(content_offset) * period_ns);
    }
    // uvcvideo restarts the sequence at every stream start; the jitters restart with it.
    rng.seed(config.timing.seed);
    normal.reset();
    DrawFrame(0);
    return 0;
  }

  // VIDIOC_STREAMOFF: the sensor stops and every buffer is the application's again.
  int StreamOff(int fd, int type) {
    if (!Owns(fd)) return EBUSY;
    if (type != int(kCapture)) return EINVAL;
    StopStreaming();
    return 0;
  }

  int Ioctl(int fd, unsigned long request, void* arg, int64_t now);
};

// One request on an open, plugged-in device, by the step that serves it.
int FakeUvcDevice::State::Ioctl(int fd, unsigned long request, void* arg, int64_t now) {
  switch (request) {
    case VIDIOC_QUERYCAP:
      return QueryCap(*static_cast<v4l2_capability*>(arg));
    case VIDIOC_ENUM_FMT:
      return EnumFormat(*static_cast<v4l2_fmtdesc*>(arg));
    case VIDIOC_ENUM_FRAMESIZES:
      return EnumFrameSize(*static_cast<v4l2_frmsizeenum*>(arg));
    case VIDIOC_ENUM_FRAMEINTERVALS:
      return EnumFrameInterval(*static_cast<v4l2_frmivalenum*>(arg));
    case VIDIOC_G_FMT:
      return GetFormat(*static_cast<v4l2_format*>(arg));
    case VIDIOC_TRY_FMT:
    case VIDIOC_S_FMT:
      return NegotiateFormat(fd, request == VIDIOC_S_FMT, *static_cast<v4l2_format*>(arg));
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM:
      return StreamParameters(fd, request == VIDIOC_S_PARM, *static_cast<v4l2_streamparm*>(arg));
    case VIDIOC_QUERYCTRL:
      return QueryCtrl(*static_cast<v4l2_queryctrl*>(arg));
    case VIDIOC_QUERYMENU:
      return QueryMenu(*static_cast<v4l2_querymenu*>(arg));
    case VIDIOC_G_CTRL:
      return GetCtrl(*static_cast<v4l2_control*>(arg));
    case VIDIOC_S_CTRL:
      return SetCtrl(*static_cast<v4l2_control*>(arg));
    case VIDIOC_REQBUFS:
      return RequestBuffers(fd, *static_cast<v4l2_requestbuffers*>(arg));
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF:
      return QueryOrQueueBuffer(fd, request == VIDIOC_QBUF, *static_cast<v4l2_buffer*>(arg));
    case VIDIOC_DQBUF:
      return DequeueBuffer(fd, *static_cast<v4l2_buffer*>(arg));
    case VIDIOC_STREAMON:
      return StreamOn(fd, *static_cast<const int*>(arg), now);
    case VIDIOC_STREAMOFF:
      return StreamOff(fd, *static_cast<const int*>(arg));
    default:
      return ENOTTY;
  }
}

FakeUvcDevice::FakeUvcDevice(FakeUvcConfig config, FakeClock& clock)
    : clock_(clock), state_(std::make_unique<State>()) {
  if (config.formats.empty()) throw std::invalid_argument("fake UVC device " + config.path + ": no formats");
  for (const FakeFormat& f : config.formats) {
    if (f.fourcc != V4L2_PIX_FMT_MJPEG && f.fourcc != V4L2_PIX_FMT_YUYV && f.fourcc != V4L2_PIX_FMT_GREY)
      throw std::invalid_argument("fake UVC device " + config.path + ": format '" + FourccName(f.fourcc) +
                                  "' is not one it can make (MJPG, YUYV, GREY)");
    if (f.sizes.empty())
      throw std::invalid_argument("fake UVC device " + config.path + ": format " + FourccName(f.fourcc) +
                                  " has no frame sizes");
    for (const FakeFrameSize& s : f.sizes)
      if (s.width <= 0 || s.height <= 0 || s.fps.empty() || *std::min_element(s.fps.begin(), s.fps.end()) <= 0)
        throw std::invalid_argument("fake UVC device " + config.path + ": " + FourccName(f.fourcc) + " " +
                                    std::to_string(s.width) + "x" + std::to_string(s.height) +
                                    " needs a positive size and at least one positive frame rate");
  }
  State& s = *state_;
  s.config = std::move(config);
  for (size_t i = 0; i < s.config.controls.size(); ++i) {
    s.control_order.push_back(i);
    s.values[s.config.controls[i].id] = s.config.controls[i].default_value;
  }
  std::sort(s.control_order.begin(), s.control_order.end(),
            [&](size_t a, size_t b) { return s.config.controls[a].id < s.config.controls[b].id; });
  s.fps = s.frame().fps.front();
}

FakeUvcDevice::~FakeUvcDevice() = default;

int FakeUvcDevice::Open(const char* path, int flags) {
  std::lock_guard<std::mutex> lock(state_->mutex);
  State& s = *state_;
  if (!path || s.config.path != path) {
    errno = ENOENT;
    return -1;
  }
  s.CatchUp(clock_.Now());
  if (s.unplugged) {
    errno = ENODEV;
    return -1;
  }
  int fd = 3;
  while (s.fds.count(fd)) ++fd;
  s.fds[fd] = flags;
  return fd;
}

int FakeUvcDevice::Close(int fd) {
  std::lock_guard<std::mutex> lock(state_->mutex);
  State& s = *state_;
  if (!s.fds.erase(fd)) {
    errno = EBADF;
    return -1;
  }
  if (s.owner == fd) {  // uvc_v4l2_release: the stream stops and its buffers go
    s.FreeBuffers();
    s.owner = -1;
  }
  return 0;
}

int FakeUvcDevice::Ioctl(int fd, unsigned long request, void* arg) {
  State& s = *state_;
  std::unique_lock<std::mutex> lock(s.mutex);
  int64_t now = clock_.Now();
  int err = s.Check(fd, now);
  if (!err) err = arg ? s.Ioctl(fd, request, arg, now) : EFAULT;
  // Blocking DQBUF: wait on the clock for the next frame, without the lock.
  while (err == EAGAIN && request == VIDIOC_DQBUF && !(s.fds.at(fd) & O_NONBLOCK)) {
    const int64_t wake = s.NextWake(now, kForever);
    lock.unlock();
    clock_.SleepUntil(wake);
    lock.lock();
    now = clock_.Now();
    err = s.Check(fd, now);
    if (!err) err = s.Ioctl(fd, request, arg, now);
  }
  if (err) {
    errno = err;
    return -1;
  }
  if (request == VIDIOC_DQBUF && s.config.faults.slow_consumer_ns > 0) {
    const int64_t until = now + s.config.faults.slow_consumer_ns;
    lock.unlock();
    clock_.SleepUntil(until);
  }
  return 0;
}

void* FakeUvcDevice::Mmap(size_t length, int prot, int flags, int fd, off_t offset) {
  State& s = *state_;
  std::lock_guard<std::mutex> lock(s.mutex);
  int err = s.Check(fd, clock_.Now());
  if (!err && (!(flags & MAP_SHARED) || !(prot & PROT_READ) || length == 0)) err = EINVAL;
  if (!err) {
    err = EINVAL;
    for (Buffer& b : s.buffers) {
      if (off_t(b.offset) != offset || length > b.memory->size) continue;
      ++b.memory->mappings;
      s.mappings[b.memory->addr] = b.memory;
      return b.memory->addr;
    }
  }
  errno = err;
  return MAP_FAILED;
}

int FakeUvcDevice::Munmap(void* addr, size_t length) {
  State& s = *state_;
  std::lock_guard<std::mutex> lock(s.mutex);
  auto it = s.mappings.find(addr);
  if (it == s.mappings.end() || length == 0 || length > it->second->size) {
    errno = EINVAL;
    return -1;
  }
  if (--it->second->mappings == 0) s.mappings.erase(it);
  return 0;
}

int FakeUvcDevice::Poll(pollfd* fds, nfds_t nfds, int timeout_ms) {
  State& s = *state_;
  std::unique_lock<std::mutex> lock(s.mutex);
  const int64_t start = clock_.Now();
  const int64_t deadline = timeout_ms < 0 ? kForever : start + int64_t(timeout_ms) * 1'000'000;
  for (;;) {
    const int64_t now = clock_.Now();
    s.CatchUp(now);
    int ready = 0;
    for (nfds_t i = 0; i < nfds; ++i) {
      pollfd& p = fds[i];
      p.revents = 0;
      if (p.fd < 0) continue;
      if (!s.fds.count(p.fd))
        p.revents = POLLNVAL;
      else if (s.unplugged)  // v4l2_poll on an unregistered device
        p.revents = POLLERR | POLLHUP | (p.events & POLLPRI);
      else if (!s.streaming || s.waiting_for_buffers)
        p.revents = POLLERR;
      else if (!s.done.empty())
        p.revents = p.events & (POLLIN | POLLRDNORM);
      if (p.revents) ++ready;
    }
    if (ready > 0 || now >= deadline) return ready;
    const int64_t wake = s.NextWake(now, deadline);
    lock.unlock();
    clock_.SleepUntil(wake);
    lock.lock();
  }
}

void FakeUvcDevice::Unplug() {
  std::lock_guard<std::mutex> lock(state_->mutex);
  state_->unplugged = true;
}

FakeUvcStats FakeUvcDevice::stats() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->stats;
}

int32_t FakeUvcDevice::control(uint32_t id) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  auto it = state_->values.find(id);
  if (it == state_->values.end()) throw std::out_of_range("fake UVC device has no control " + std::to_string(id));
  return it->second;
}

}  // namespace hanimcap::capture
