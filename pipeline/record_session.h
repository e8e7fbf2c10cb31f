// Recording several cameras into a session, as `hanimcap record` and `live` run it and `bench
// record` measures it: one thread per camera, each writing its MJPEG frames unchanged (nothing is
// decoded on the record path); a live status line; a camera that fails stops alone while the others
// go on; a stop request (SIGINT) ends every camera cleanly with everything written.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "capture/fake_uvc_device.h"
#include "capture/frame.h"
#include "capture/frame_sync.h"
#include "capture/v4l2_camera.h"
#include "pipeline/observer.h"
#include "util/version.h"

namespace hanimcap::pipeline {

struct RecordOptions {
  std::vector<std::string> devices;  // /dev/videoN or fake:... (pipeline/capture_devices.h)
  std::vector<std::string> names;    // per device; empty: cam0, cam1, ...
  std::string out;                   // the session folder to create
  // Asked of every camera (capture::V4L2CameraOptions: size, rate, exposure, gain, buffers).
  capture::V4L2CameraOptions camera;
  double duration_s = 0;  // 0: until stopped; measured per camera on its own frames' host clock
  // Set from a signal handler: every camera stops at its next frame and the session is closed.
  const std::atomic<bool>* stop = nullptr;
  // Also called with every frame recorded, on the camera's thread (live: into the solver). Must not
  // block long: a camera whose thread stalls drops frames.
  std::function<void(int camera, const capture::Frame& frame)> on_frame;
  // Called once every camera is open and before the first frame, with what they were granted.
  std::function<void(const std::vector<capture::CameraInfo>& cameras)> on_open;
  // Appended to the status line (live: what the solver is doing).
  std::function<std::string()> status;
  // Called about ten times a second on the calling thread while recording (live: the preview
  // window, which must be drawn from one thread).
  std::function<void()> on_tick;
  // Copied into the session and named in session.json, so that it solves again offline; optional.
  std::string rig_file;
  std::string markers_file;
  std::string created_by = util::CreatedBy("record");
  Observer observer;  // the status line ("rec")

  // Throws std::invalid_argument for no device, a name count that is not the device count, no out
  // folder or a negative duration.
  void Check() const;
};

struct CameraRecording {
  std::string name, device;
  capture::V4L2Granted granted;
  capture::V4L2CameraStats stats;             // frames, drops (sequence gaps), error and truncated frames
  std::optional<capture::FakeUvcStats> fake;  // fake cameras: what the device saw (dropped_no_buffer...)
  uint64_t written = 0;
  // The camera thread's CPU time: dequeue, copy, checksum, write (a fake camera's driver work, which
  // ran on that thread where a real driver's runs in the kernel, taken off: FakeUvcStats).
  double cpu_seconds = 0;
  double system_seconds = 0;  // of which in the kernel (writing to the page cache, waiting in poll)
  std::string error;          // why it stopped early (unplugged, stalled), empty when it ran to the end
};

struct RecordResult {
  std::vector<CameraRecording> cameras;
  double seconds = 0;        // wall time from the first camera started to the last one stopped
  uint64_t bytes = 0;        // payload bytes written
  std::string writer_error;  // the session could not be written on (disk full): every camera stopped
  // The recorded frames grouped into frame sets (each camera's clock moved onto the host's by the
  // median of host - device, capture/clock_alignment.h), within half a frame.
  capture::FrameSyncStats sync;
  std::vector<int64_t> clock_shift_ns;
  bool ok() const;  // every camera ran to the end and everything was written
};

// Opens every camera (all must open: a problem at the start is an error before anything is
// recorded, thrown as capture::V4L2Error / std::invalid_argument naming the device), creates the
// session (capture::SessionError if it exists), records until the duration, the stop flag, or
// every camera stopped, then closes the session and writes capture.json beside session.json: what
// each camera was asked and granted, its counts, its error, the frame sets' skew.
RecordResult RecordSession(const RecordOptions& options);

}  // namespace hanimcap::pipeline
