#include "pipeline/capture_devices.h"

namespace hanimcap::pipeline {
namespace {

// Every fake camera of a process shares one clock of its kind, as real cameras share the host's.
capture::FakeClock& FakeClockFor(bool simulated) {
  static capture::RealClock real;
  static capture::SimulatedClock simulated_clock;
  return simulated ? static_cast<capture::FakeClock&>(simulated_clock) : real;
}

std::unique_ptr<capture::FakeUvcDevice> MakeFake(const std::string& device) {
  capture::FakeDeviceSpec spec = capture::ParseFakeDeviceName(device);
  capture::FakeClock& clock = FakeClockFor(spec.simulated_clock);
  if (spec.plays_recording) {
    // The first such fake of the process fixes the epoch on its clock: together they replay the
    // recorded rig as it was, synchronised.
    static const int64_t real_epoch = FakeClockFor(false).Now();
    static const int64_t simulated_epoch = FakeClockFor(true).Now();
    spec.config.timing.frame_epoch_ns = spec.simulated_clock ? simulated_epoch : real_epoch;
  }
  return std::make_unique<capture::FakeUvcDevice>(std::move(spec.config), clock);
}

}  // namespace

CaptureDevice OpenCaptureDevice(const std::string& device, const capture::V4L2CameraOptions& options) {
  CaptureDevice d;
  d.device = device;
  if (capture::IsFakeDeviceName(device)) d.fake = MakeFake(device);
  d.camera = std::make_unique<capture::V4L2Camera>(d.syscalls(), device, options);
  return d;
}

capture::DeviceDescription DescribeCaptureDevice(const std::string& device) {
  if (!capture::IsFakeDeviceName(device)) return capture::DescribeDevice(capture::RealV4L2Syscalls(), device);
  const std::unique_ptr<capture::FakeUvcDevice> fake = MakeFake(device);
  return capture::DescribeDevice(*fake, device);
}

}  // namespace hanimcap::pipeline
