// A webcam as a FrameSource, written directly on the V4L2 API (not OpenCV's VideoCapture, which
// hides sequence numbers, timestamps, buffer errors and what the driver really granted): opened
// non-blocking, format, size and rate negotiated and read back, the controls motion capture needs
// set and read back, MMAP streaming (4-8 buffers; poll, dequeue until EAGAIN, requeue at once),
// device and host timestamps, drops counted from sequence gaps, broken frames counted and skipped.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "capture/frame_source.h"
#include "capture/v4l2_syscalls.h"

namespace hanimcap::capture {

// A device that cannot be used, in words a user can act on: which device, what failed, what to do.
struct V4L2Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct V4L2CameraOptions {
  std::string name = "cam0";  // the camera's name in a session
  // The first of these the device offers is used: MJPEG keeps USB 2 bandwidth for 720p at 30 fps
  // and is recorded as it comes; YUYV and GREY are recorded as gray (the Y plane).
  std::vector<PixelFormat> formats = {PixelFormat::kMjpeg, PixelFormat::kGray8};
  bool allow_yuyv = true;  // YUYV (recorded as gray) when neither is offered
  int width = 1280;
  int height = 720;
  double fps = 30;
  // Manual exposure, in us (V4L2 counts 100 us units); nullopt leaves the camera's exposure alone.
  // Motion blur is the enemy of corner accuracy: a limb at 2 m/s moves 4 mm in 2 ms.
  std::optional<double> exposure_us;
  std::optional<int> gain;
  // Exposure priority off (the camera may not stretch the frame interval in the dark), autofocus
  // off (focus changes the intrinsics), auto white balance off. Controls the device lacks are
  // skipped and noted in V4L2Granted::notes.
  bool mocap_controls = true;
  int buffers = 6;  // asked of the driver; 4-8 granted, fewer is an error
  // Next() waits this long for a frame before reporting the camera stalled (an error).
  int stall_timeout_ms = 2000;

  // Check(): throws std::invalid_argument naming the field for a width or height below 1, an fps
  // or exposure_us that is not positive and finite, or a stall_timeout_ms below 1 (the driver
  // adjusts the rest: buffers are clamped to 4-8, gain and exposure to the camera's ranges).
  void Check() const;
};

// A control as set and read back.
struct ControlSetting {
  std::string name;
  int32_t asked = 0;
  int32_t got = 0;
};

// What the driver granted, which may differ from what was asked.
struct V4L2Granted {
  std::string device;
  std::string card;  // VIDIOC_QUERYCAP
  std::string driver;
  std::string bus_info;
  PixelFormat format = PixelFormat::kMjpeg;  // as recorded
  uint32_t fourcc = 0;                       // as streamed (YUYV is recorded as GREY)
  int width = 0;
  int height = 0;
  double fps = 0;
  int buffers = 0;
  std::vector<ControlSetting> controls;
  // One line per setting the driver changed or lacked ("asked 1280x720 at 60 fps, got 30 fps").
  std::vector<std::string> notes;
};

struct V4L2CameraStats {
  uint64_t frames = 0;          // delivered by Next()
  uint64_t dropped = 0;         // sequence numbers never seen (lost before reaching us)
  uint64_t error_frames = 0;    // V4L2_BUF_FLAG_ERROR: skipped
  uint64_t truncated_jpeg = 0;  // MJPEG without SOI / EOI: skipped
  uint64_t bytes = 0;           // payload bytes delivered
  int64_t last_t_ns = 0;        // device timestamp of the last frame delivered
};

class V4L2Camera : public FrameSource {
 public:
  // Opens `device` and starts streaming. Throws V4L2Error: no such device, not a capture device,
  // permission denied, busy (EBUSY: another program has it), no format or size that fits, too few
  // buffers, no USB bandwidth (ENOSPC on STREAMON: lower the size or rate, use MJPEG, or spread
  // the cameras over USB controllers); std::invalid_argument, before opening, for options that
  // fail Check().
  V4L2Camera(V4L2Syscalls& sys, const std::string& device, V4L2CameraOptions options = {});
  ~V4L2Camera() override;  // stops streaming, unmaps, closes
  V4L2Camera(const V4L2Camera&) = delete;
  V4L2Camera& operator=(const V4L2Camera&) = delete;

  const std::vector<CameraInfo>& cameras() const override { return cameras_; }
  // The next good frame (camera 0): data as the camera sent it (YUYV: the Y plane), seq, the
  // buffer's timestamp as t_ns, the host clock at dequeue as host_t_ns; gray is not decoded (the
  // record path keeps the bytes). nullopt after Stop() or when the camera failed: error() then
  // says why (unplugged, stalled).
  std::optional<Frame> Next() override;
  // Makes Next() return nullopt within a poll period; safe from any thread (a signal handler's
  // flag is polled instead: Stop() is not async-signal-safe).
  void Stop() { stop_ = true; }

  const V4L2Granted& granted() const { return granted_; }
  V4L2CameraStats stats() const;
  const std::string& error() const { return error_; }

 private:
  struct Buffer {
    void* start = nullptr;
    size_t length = 0;
  };
  void Configure(const V4L2CameraOptions& options);
  void SetControls(const V4L2CameraOptions& options);
  void StartStreaming(int buffers);
  bool DequeueAll();  // false: the device failed (error_ set)
  void Fail(const std::string& what);
  void Release();  // stops streaming, unmaps, closes: the destructor, and a constructor that failed

  V4L2Syscalls& sys_;
  std::string device_;
  V4L2CameraOptions options_;
  int fd_ = -1;
  int bytes_per_line_ = 0;
  bool streaming_ = false;
  std::vector<Buffer> buffers_;
  std::deque<Frame> pending_;
  std::vector<CameraInfo> cameras_;
  V4L2Granted granted_;
  mutable std::mutex stats_mutex_;  // stats() is read by status displays on other threads
  V4L2CameraStats stats_;
  int64_t next_seq_ = -1;
  int64_t last_frame_host_ns_ = 0;
  std::atomic<bool> stop_{false};
  std::string error_;
};

// ---- discovery (hanimcap devices) ------------------------------------------------------------

struct DeviceControl {
  uint32_t id = 0;
  std::string name;
  std::string type;  // "int", "bool", "menu"
  int32_t minimum = 0, maximum = 0, step = 1, default_value = 0, value = 0;
  std::vector<std::pair<int32_t, std::string>> menu;
};

struct DeviceFrameSize {
  int width = 0;
  int height = 0;
  std::vector<double> fps;
};

struct DeviceFormat {
  std::string fourcc;       // "MJPG"
  std::string description;  // "Motion-JPEG"
  std::vector<DeviceFrameSize> sizes;
};

struct DeviceDescription {
  std::string path, card, driver, bus_info;
  bool capture = false;  // a video capture device (not a metadata or output node)
  std::vector<DeviceFormat> formats;
  std::vector<DeviceControl> controls;
};

// Queries one device (it need not be free: nothing is streamed). Throws V4L2Error.
DeviceDescription DescribeDevice(V4L2Syscalls& sys, const std::string& device);
// /dev/video* in number order (each may be a capture node or not: DescribeDevice tells).
std::vector<std::string> ListVideoDevices();

}  // namespace hanimcap::capture
