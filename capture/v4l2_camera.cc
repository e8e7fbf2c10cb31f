#include "capture/v4l2_camera.h"

#include <dirent.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "capture/fourcc.h"
#include "util/option_check.h"

namespace hanimcap::capture {
namespace {

constexpr int kMinBuffers = 4;
constexpr int kMaxBuffers = 8;
constexpr int kPollPeriodMs = 50;  // how soon Next() notices Stop()

uint32_t Fourcc(PixelFormat format) { return format == PixelFormat::kMjpeg ? V4L2_PIX_FMT_MJPEG : V4L2_PIX_FMT_GREY; }

std::string CString(const uint8_t* s, size_t n) {
  return std::string(reinterpret_cast<const char*>(s), strnlen(reinterpret_cast<const char*>(s), n));
}

// What to tell a user about a failed call on a camera, errno by errno.
std::string Advice(int err) {
  switch (err) {
    case ENOENT:
      return "no such device; `hanimcap devices` lists the cameras there are";
    case EACCES:
    case EPERM:
      return "permission denied; add yourself to the video group (sudo usermod -aG video $USER) and log in again";
    case EBUSY:
      return "the camera is busy: another program (a browser, a video call, another hanimcap) is using it; close it "
             "and try again (`fuser /dev/videoN` names it)";
    case ENOSPC:
      return "not enough USB bandwidth for this camera with the others on the same controller; use MJPEG, a lower "
             "size or rate, or plug the cameras into different USB controllers (`lsusb -t` shows them)";
    case ENODEV:
      return "the camera was unplugged or its driver failed; plug it in again (dmesg says why it went)";
    case ENOMEM:
      return "the driver could not allocate the buffers; ask fewer or close other camera programs";
    default:
      return std::strerror(err);
  }
}

int64_t TimevalNs(const timeval& tv) {
  return static_cast<int64_t>(tv.tv_sec) * 1'000'000'000 + static_cast<int64_t>(tv.tv_usec) * 1000;
}

// A JPEG as cameras send it: SOI first, EOI last (some cameras pad the buffer with zeros after it).
bool CompleteJpeg(const uint8_t* p, size_t n) {
  if (n < 4 || p[0] != 0xff || p[1] != 0xd8) return false;
  while (n > 2 && p[n - 1] == 0) --n;
  return p[n - 2] == 0xff && p[n - 1] == 0xd9;
}

// VIDIOC_QUERYCAP: the node's capabilities (the device node's own where the driver says them).
uint32_t QueryCapabilities(V4L2Syscalls& sys, int fd, const std::string& device, std::string* card, std::string* driver,
                           std::string* bus_info) {
  v4l2_capability cap{};
  if (sys.Ioctl(fd, VIDIOC_QUERYCAP, &cap) < 0)
    throw V4L2Error(device + ": not a V4L2 device (VIDIOC_QUERYCAP: " + Advice(errno) + ")");
  *card = CString(cap.card, sizeof cap.card);
  *driver = CString(cap.driver, sizeof cap.driver);
  *bus_info = CString(cap.bus_info, sizeof cap.bus_info);
  return (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
}

double IntervalFps(const v4l2_fract& f) {
  return f.numerator > 0 ? static_cast<double>(f.denominator) / f.numerator : 0;
}

}  // namespace

void V4L2CameraOptions::Check() const {
  util::CheckOption(width >= 1, "V4L2CameraOptions::width", width, "must be at least 1");
  util::CheckOption(height >= 1, "V4L2CameraOptions::height", height, "must be at least 1");
  util::CheckOption(std::isfinite(fps) && fps > 0, "V4L2CameraOptions::fps", fps, "must be positive and finite");
  if (exposure_us)
    util::CheckOption(std::isfinite(*exposure_us) && *exposure_us > 0, "V4L2CameraOptions::exposure_us", *exposure_us,
                      "must be positive and finite when set");
  util::CheckOption(stall_timeout_ms >= 1, "V4L2CameraOptions::stall_timeout_ms", stall_timeout_ms,
                    "must be at least 1");
}

V4L2Camera::V4L2Camera(V4L2Syscalls& sys, const std::string& device, V4L2CameraOptions options)
    : sys_(sys), device_(device), options_(std::move(options)) {
  options_.Check();
  granted_.device = device;
  fd_ = sys_.Open(device.c_str(), O_RDWR | O_NONBLOCK);
  if (fd_ < 0) throw V4L2Error(device + ": cannot open: " + Advice(errno));
  try {
    Configure(options_);
    SetControls(options_);
    StartStreaming(options_.buffers);
  } catch (...) {
    Release();
    throw;
  }
  CameraInfo info;
  info.name = options_.name;
  info.width = granted_.width;
  info.height = granted_.height;
  info.fps = granted_.fps;
  info.format = granted_.format;
  info.device = device;
  cameras_.push_back(info);
}

V4L2Camera::~V4L2Camera() { Release(); }

void V4L2Camera::Release() {
  if (fd_ < 0) return;
  // The device may be gone: nothing here can fail in a way worth reporting.
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    sys_.Ioctl(fd_, VIDIOC_STREAMOFF, &type);
    streaming_ = false;
  }
  for (Buffer& b : buffers_)
    if (b.start) sys_.Munmap(b.start, b.length);
  if (!buffers_.empty()) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    sys_.Ioctl(fd_, VIDIOC_REQBUFS, &req);
  }
  buffers_.clear();
  sys_.Close(fd_);
  fd_ = -1;
}

void V4L2Camera::Configure(const V4L2CameraOptions& options) {
  const uint32_t caps = QueryCapabilities(sys_, fd_, device_, &granted_.card, &granted_.driver, &granted_.bus_info);
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    throw V4L2Error(device_ + " (" + granted_.card +
                    "): not a video capture node; UVC cameras also have a metadata "
                    "node: try the neighbouring /dev/video number (`hanimcap devices`)");
  if (!(caps & V4L2_CAP_STREAMING))
    throw V4L2Error(device_ + " (" + granted_.card + "): the driver cannot stream to memory-mapped buffers");

  std::vector<uint32_t> offered;
  v4l2_fmtdesc desc{};
  desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  for (; sys_.Ioctl(fd_, VIDIOC_ENUM_FMT, &desc) == 0; ++desc.index) offered.push_back(desc.pixelformat);
  auto has = [&](uint32_t f) { return std::find(offered.begin(), offered.end(), f) != offered.end(); };
  uint32_t fourcc = 0;
  for (PixelFormat f : options.formats)
    if (!fourcc && has(Fourcc(f))) fourcc = Fourcc(f);
  if (!fourcc && options.allow_yuyv && has(V4L2_PIX_FMT_YUYV)) fourcc = V4L2_PIX_FMT_YUYV;
  if (!fourcc) {
    std::string list;
    for (uint32_t f : offered) list += (list.empty() ? "" : ", ") + FourccName(f);
    throw V4L2Error(device_ + ": offers none of the formats hanimcap records (MJPG, GREY, YUYV); it offers " +
                    (list.empty() ? "none" : list));
  }

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<uint32_t>(options.width);
  fmt.fmt.pix.height = static_cast<uint32_t>(options.height);
  fmt.fmt.pix.pixelformat = fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (sys_.Ioctl(fd_, VIDIOC_S_FMT, &fmt) < 0)
    throw V4L2Error(device_ + ": cannot set the format (VIDIOC_S_FMT): " + Advice(errno));
  if (fmt.fmt.pix.pixelformat != fourcc)
    throw V4L2Error(device_ + ": asked " + FourccName(fourcc) + ", the driver gave " +
                    FourccName(fmt.fmt.pix.pixelformat));
  granted_.fourcc = fourcc;
  granted_.format = fourcc == V4L2_PIX_FMT_MJPEG ? PixelFormat::kMjpeg : PixelFormat::kGray8;
  granted_.width = static_cast<int>(fmt.fmt.pix.width);
  granted_.height = static_cast<int>(fmt.fmt.pix.height);
  bytes_per_line_ = static_cast<int>(fmt.fmt.pix.bytesperline);
  if (granted_.width != options.width || granted_.height != options.height)
    granted_.notes.push_back("asked " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                             ", the driver gave " + std::to_string(granted_.width) + "x" +
                             std::to_string(granted_.height));
  if (fourcc == V4L2_PIX_FMT_YUYV) granted_.notes.push_back("streaming YUYV, recorded as gray (the Y plane)");

  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  // 1000/(1000 fps) says 29.97 as well as 30.
  parm.parm.capture.timeperframe = {1000, static_cast<uint32_t>(std::lround(options.fps * 1000))};
  if (sys_.Ioctl(fd_, VIDIOC_S_PARM, &parm) < 0 || sys_.Ioctl(fd_, VIDIOC_G_PARM, &parm) < 0) {
    granted_.notes.push_back(
        "the driver does not let the frame rate be set (VIDIOC_S_PARM: " + std::string(std::strerror(errno)) + ")");
  }
  granted_.fps = IntervalFps(parm.parm.capture.timeperframe);
  if (granted_.fps > 0 && std::abs(granted_.fps - options.fps) > 1e-3 * options.fps) {
    char line[160];
    std::snprintf(line, sizeof line, "asked %.3g fps, the driver gave %.4g fps at %dx%d", options.fps, granted_.fps,
                  granted_.width, granted_.height);
    granted_.notes.push_back(line);
  }
  if (granted_.fps <= 0) granted_.fps = options.fps;
}

void V4L2Camera::SetControls(const V4L2CameraOptions& options) {
  auto set = [&](uint32_t id, int32_t value, const char* what) {
    v4l2_queryctrl q{};
    q.id = id;
    if (sys_.Ioctl(fd_, VIDIOC_QUERYCTRL, &q) < 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
      granted_.notes.push_back(std::string("the camera has no control for ") + what);
      return;
    }
    v4l2_control c{id, value};
    if (sys_.Ioctl(fd_, VIDIOC_S_CTRL, &c) < 0) {
      if (errno == ENODEV) throw V4L2Error(device_ + ": " + Advice(errno));
      granted_.notes.push_back(std::string("could not set ") + what + " (" + CString(q.name, sizeof q.name) + ") to " +
                               std::to_string(value) + ": " + std::strerror(errno));
    }
    c = {id, 0};
    if (sys_.Ioctl(fd_, VIDIOC_G_CTRL, &c) < 0) return;
    granted_.controls.push_back({CString(q.name, sizeof q.name), value, c.value});
    if (c.value != value)
      granted_.notes.push_back(std::string(what) + ": asked " + std::to_string(value) + ", the driver set " +
                               std::to_string(c.value) + " (range " + std::to_string(q.minimum) + ".." +
                               std::to_string(q.maximum) + ")");
  };
  if (options.exposure_us) {
    set(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "manual exposure");
    set(V4L2_CID_EXPOSURE_ABSOLUTE, static_cast<int32_t>(std::lround(*options.exposure_us / 100)),
        "exposure (100 us units)");
  }
  if (options.gain) set(V4L2_CID_GAIN, *options.gain, "gain");
  if (options.mocap_controls) {
    set(V4L2_CID_EXPOSURE_AUTO_PRIORITY, 0, "exposure priority off");
    set(V4L2_CID_FOCUS_AUTO, 0, "autofocus off");
    set(V4L2_CID_AUTO_WHITE_BALANCE, 0, "auto white balance off");
  }
}

void V4L2Camera::StartStreaming(int buffers) {
  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(std::clamp(buffers, kMinBuffers, kMaxBuffers));
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (sys_.Ioctl(fd_, VIDIOC_REQBUFS, &req) < 0)
    throw V4L2Error(device_ + ": cannot allocate buffers (VIDIOC_REQBUFS): " + Advice(errno));
  buffers_.resize(req.count);  // from here on the destructor frees them
  if (req.count < static_cast<uint32_t>(kMinBuffers))
    throw V4L2Error(device_ + ": the driver granted " + std::to_string(req.count) + " buffers; at least " +
                    std::to_string(kMinBuffers) + " are needed not to drop frames");
  granted_.buffers = static_cast<int>(req.count);
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (sys_.Ioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) throw V4L2Error(device_ + ": VIDIOC_QUERYBUF: " + Advice(errno));
    void* p = sys_.Mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (p == MAP_FAILED) throw V4L2Error(device_ + ": cannot map buffer " + std::to_string(i) + ": " + Advice(errno));
    buffers_[i] = {p, b.length};
    if (sys_.Ioctl(fd_, VIDIOC_QBUF, &b) < 0) throw V4L2Error(device_ + ": VIDIOC_QBUF: " + Advice(errno));
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (sys_.Ioctl(fd_, VIDIOC_STREAMON, &type) < 0)
    throw V4L2Error(device_ + ": cannot start streaming " + FourccName(granted_.fourcc) + " " +
                    std::to_string(granted_.width) + "x" + std::to_string(granted_.height) + ": " + Advice(errno));
  streaming_ = true;
  last_frame_host_ns_ = sys_.MonotonicNs();
}

std::optional<Frame> V4L2Camera::Next() {
  while (pending_.empty()) {
    if (stop_ || !error_.empty()) return std::nullopt;
    pollfd p{fd_, POLLIN, 0};
    const int r = sys_.Poll(&p, 1, kPollPeriodMs);
    if (r < 0 && errno != EINTR) {
      Fail("poll failed: " + Advice(errno));
      break;
    }
    // POLLERR without ENODEV from the dequeue below would be a driver that stopped streaming.
    if (r > 0 && (p.revents & (POLLIN | POLLERR | POLLHUP))) {
      if (!DequeueAll()) break;
      if (pending_.empty() && (p.revents & (POLLERR | POLLHUP)) && error_.empty()) {
        Fail("the driver stopped streaming (poll reported an error)");
        break;
      }
    }
    if (pending_.empty() && sys_.MonotonicNs() - last_frame_host_ns_ > int64_t{options_.stall_timeout_ms} * 1'000'000) {
      Fail("no frame for " + std::to_string(options_.stall_timeout_ms) +
           " ms: the camera stalled (a loose cable, a hub without power, or too little USB bandwidth)");
      break;
    }
  }
  if (pending_.empty()) return std::nullopt;
  Frame f = std::move(pending_.front());
  pending_.pop_front();
  return f;
}

bool V4L2Camera::DequeueAll() {
  // Until EAGAIN, but one round of the buffers at most: a consumer slower than the camera would
  // otherwise never get back to its caller.
  for (size_t round = 0; round < buffers_.size(); ++round) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (sys_.Ioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
      if (errno == EAGAIN) return true;
      if (errno == EINTR) continue;
      Fail("VIDIOC_DQBUF: " + Advice(errno));
      return false;
    }
    const int64_t host_ns = sys_.MonotonicNs();
    last_frame_host_ns_ = host_ns;
    const Buffer& buf = buffers_.at(b.index);
    const auto* bytes = static_cast<const uint8_t*>(buf.start);
    const size_t used = std::min<size_t>(b.bytesused, buf.length);
    Frame f;
    bool good = false;
    {
      std::lock_guard lock(stats_mutex_);
      if (next_seq_ >= 0 && static_cast<int64_t>(b.sequence) > next_seq_)
        stats_.dropped += static_cast<uint64_t>(b.sequence - next_seq_);
      next_seq_ = static_cast<int64_t>(b.sequence) + 1;
      if (b.flags & V4L2_BUF_FLAG_ERROR) {
        ++stats_.error_frames;
      } else if (granted_.fourcc == V4L2_PIX_FMT_MJPEG && !CompleteJpeg(bytes, used)) {
        ++stats_.truncated_jpeg;
      } else {
        good = true;
      }
    }
    if (good) {
      f.seq = b.sequence;
      f.t_ns = TimevalNs(b.timestamp);
      f.host_t_ns = host_ns;
      f.flags = kFlagKeyframe;
      const int w = granted_.width, h = granted_.height;
      if (granted_.fourcc == V4L2_PIX_FMT_MJPEG) {
        f.data.assign(bytes, bytes + used);
      } else {
        // Rows may be padded (bytesperline); YUYV's luma is every other byte.
        const int step = granted_.fourcc == V4L2_PIX_FMT_YUYV ? 2 : 1;
        const size_t stride = bytes_per_line_ > 0 ? bytes_per_line_ : static_cast<size_t>(w * step);
        if (used < stride * (h - 1) + static_cast<size_t>(w * step)) {
          std::lock_guard lock(stats_mutex_);
          ++stats_.truncated_jpeg;  // a short raw frame: as broken as a truncated JPEG
          good = false;
        } else {
          f.data.resize(static_cast<size_t>(w) * h);
          for (int y = 0; y < h; ++y) {
            const uint8_t* row = bytes + stride * y;
            uint8_t* out = f.data.data() + static_cast<size_t>(w) * y;
            if (step == 1)
              std::memcpy(out, row, w);
            else
              for (int x = 0; x < w; ++x) out[x] = row[2 * x];
          }
        }
      }
    }
    // Requeue at once: the driver fills buffers only while we hold few.
    if (sys_.Ioctl(fd_, VIDIOC_QBUF, &b) < 0) {
      Fail("VIDIOC_QBUF: " + Advice(errno));
      return false;
    }
    if (good) {
      std::lock_guard lock(stats_mutex_);
      ++stats_.frames;
      stats_.bytes += f.data.size();
      stats_.last_t_ns = f.t_ns;
      pending_.push_back(std::move(f));
    }
  }
  return true;
}

void V4L2Camera::Fail(const std::string& what) {
  if (error_.empty()) error_ = device_ + " (" + options_.name + "): " + what;
}

V4L2CameraStats V4L2Camera::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

// ---- discovery ---------------------------------------------------------------------------------

DeviceDescription DescribeDevice(V4L2Syscalls& sys, const std::string& device) {
  DeviceDescription d;
  d.path = device;
  const int fd = sys.Open(device.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) throw V4L2Error(device + ": cannot open: " + Advice(errno));
  struct Closer {
    V4L2Syscalls& sys;
    int fd;
    ~Closer() { sys.Close(fd); }
  } closer{sys, fd};
  const uint32_t caps = QueryCapabilities(sys, fd, device, &d.card, &d.driver, &d.bus_info);
  d.capture = (caps & V4L2_CAP_VIDEO_CAPTURE) != 0;
  if (!d.capture) return d;

  v4l2_fmtdesc f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  for (; sys.Ioctl(fd, VIDIOC_ENUM_FMT, &f) == 0; ++f.index) {
    DeviceFormat format{FourccName(f.pixelformat), CString(f.description, sizeof f.description), {}};
    v4l2_frmsizeenum s{};
    s.pixel_format = f.pixelformat;
    for (; sys.Ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &s) == 0; ++s.index) {
      // Stepwise sizes (rare on webcams): the largest stands for the range.
      const bool discrete = s.type == V4L2_FRMSIZE_TYPE_DISCRETE;
      DeviceFrameSize size{static_cast<int>(discrete ? s.discrete.width : s.stepwise.max_width),
                           static_cast<int>(discrete ? s.discrete.height : s.stepwise.max_height),
                           {}};
      v4l2_frmivalenum iv{};
      iv.pixel_format = f.pixelformat;
      iv.width = static_cast<uint32_t>(size.width);
      iv.height = static_cast<uint32_t>(size.height);
      for (; sys.Ioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) == 0; ++iv.index) {
        size.fps.push_back(IntervalFps(iv.type == V4L2_FRMIVAL_TYPE_DISCRETE ? iv.discrete : iv.stepwise.min));
        if (iv.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;
      }
      format.sizes.push_back(std::move(size));
      if (!discrete) break;
    }
    d.formats.push_back(std::move(format));
  }

  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (sys.Ioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    const bool shown =
        !(q.flags & V4L2_CTRL_FLAG_DISABLED) &&
        (q.type == V4L2_CTRL_TYPE_INTEGER || q.type == V4L2_CTRL_TYPE_BOOLEAN || q.type == V4L2_CTRL_TYPE_MENU);
    if (shown) {
      DeviceControl c;
      c.id = q.id;
      c.name = CString(q.name, sizeof q.name);
      c.type = q.type == V4L2_CTRL_TYPE_INTEGER ? "int" : q.type == V4L2_CTRL_TYPE_BOOLEAN ? "bool" : "menu";
      c.minimum = q.minimum;
      c.maximum = q.maximum;
      c.step = q.step;
      c.default_value = q.default_value;
      v4l2_control value{q.id, 0};
      c.value = sys.Ioctl(fd, VIDIOC_G_CTRL, &value) == 0 ? value.value : q.default_value;
      if (q.type == V4L2_CTRL_TYPE_MENU) {
        for (int32_t i = q.minimum; i <= q.maximum; ++i) {
          v4l2_querymenu m{};
          m.id = q.id;
          m.index = static_cast<uint32_t>(i);
          if (sys.Ioctl(fd, VIDIOC_QUERYMENU, &m) == 0) c.menu.emplace_back(i, CString(m.name, sizeof m.name));
        }
      }
      d.controls.push_back(std::move(c));
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  return d;
}

std::vector<std::string> ListVideoDevices() {
  std::vector<std::pair<int, std::string>> found;
  if (DIR* dir = opendir("/dev")) {
    while (const dirent* e = readdir(dir)) {
      int n = 0, end = 0;
      if (std::sscanf(e->d_name, "video%d%n", &n, &end) == 1 && e->d_name[end] == '\0')
        found.emplace_back(n, std::string("/dev/") + e->d_name);
    }
    closedir(dir);
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& [n, path] : found) out.push_back(path);
  return out;
}

}  // namespace hanimcap::capture
