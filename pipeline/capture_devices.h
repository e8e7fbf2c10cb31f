// The cameras a command line names: V4L2 devices (/dev/video0) or fake UVC cameras
// ("fake:pattern", "fake:SESSION@cam0,unplug_at=90": capture/fake_uvc_device.h), opened alike, so
// that record, live and devices run unchanged on both.
#pragma once

#include <memory>
#include <string>

#include "capture/fake_uvc_device.h"
#include "capture/v4l2_camera.h"

namespace hanimcap::pipeline {

struct CaptureDevice {
  std::string device;                                   // as named
  std::unique_ptr<capture::SimulatedClock> fake_clock;  // fake cameras on simulated time: their own
  std::unique_ptr<capture::FakeUvcDevice> fake;         // fake cameras only
  std::unique_ptr<capture::V4L2Camera> camera;          // streaming
  capture::V4L2Syscalls& syscalls() const { return fake ? *fake : capture::RealV4L2Syscalls(); }
};

// Opens and starts one camera. Throws capture::V4L2Error (device problems), std::invalid_argument
// (a malformed fake name) or capture::SessionError (a fake's session cannot be read).
CaptureDevice OpenCaptureDevice(const std::string& device, const capture::V4L2CameraOptions& options);

// DescribeDevice for either kind.
capture::DeviceDescription DescribeCaptureDevice(const std::string& device);

}  // namespace hanimcap::pipeline
