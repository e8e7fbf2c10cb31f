// What a fake UVC camera is: the formats, frame sizes and rates it offers, its controls, the
// faults it shows, its timing and the content of its frames. capture/fake_uvc_device.h plays one;
// capture/fake_frame_content.h makes the usual ones.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace hanimcap::capture {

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
  // as uvcvideo does. Empty: the generated test pattern (FakeTestPattern: a checkerboard over a ramp; MJPEG frames
  // carry "hanimcap fake seq=N" in a COM segment after SOI, raw frames the sequence number in their
  // first 8 bytes, little-endian).
  std::function<std::vector<uint8_t>(uint32_t fourcc, int width, int height, uint64_t seq)> content;
};

}  // namespace hanimcap::capture
