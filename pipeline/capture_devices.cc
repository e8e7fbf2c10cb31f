#include "pipeline/capture_devices.h"

namespace hanimcap::pipeline {
namespace {

// Fakes on the real clock share it, as real cameras share the host's. A fake on simulated time gets
// a clock of its own, which moves only when that camera's consumer waits: the camera of an ideal
// host that is never late, so a recording of several such fakes is the same on any machine,
// however its threads are scheduled (one clock shared by several threads would move for them all).
// Every simulated clock starts at the same time, so fakes replaying one recording stay in step.
struct FakeCamera {
  std::unique_ptr<capture::SimulatedClock> own_clock;  // simulated time only
  std::unique_ptr<capture::FakeUvcDevice> device;
};

FakeCamera MakeFake(const std::string& device) {
  static capture::RealClock real_clock;
  capture::FakeDeviceSpec spec = capture::ParseFakeDeviceName(device);
  FakeCamera fake;
  if (spec.simulated_clock) fake.own_clock = std::make_unique<capture::SimulatedClock>();
  capture::FakeClock& clock = fake.own_clock ? static_cast<capture::FakeClock&>(*fake.own_clock) : real_clock;
  if (spec.plays_recording) {
    // One epoch for every such fake of the process: together they replay the recorded rig as it
    // was, synchronised. On the real clock the first fake fixes it.
    static const int64_t real_epoch = real_clock.Now();
    spec.config.timing.frame_epoch_ns = spec.simulated_clock ? capture::SimulatedClock::kDefaultStartNs : real_epoch;
  }
  fake.device = std::make_unique<capture::FakeUvcDevice>(std::move(spec.config), clock);
  return fake;
}

}  // namespace

CaptureDevice OpenCaptureDevice(const std::string& device, const capture::V4L2CameraOptions& options) {
  CaptureDevice d;
  d.device = device;
  if (capture::IsFakeDeviceName(device)) {
    FakeCamera fake = MakeFake(device);
    d.fake_clock = std::move(fake.own_clock);
    d.fake = std::move(fake.device);
  }
  d.camera = std::make_unique<capture::V4L2Camera>(d.syscalls(), device, options);
  return d;
}

capture::DeviceDescription DescribeCaptureDevice(const std::string& device) {
  if (!capture::IsFakeDeviceName(device)) return capture::DescribeDevice(capture::RealV4L2Syscalls(), device);
  const FakeCamera fake = MakeFake(device);
  return capture::DescribeDevice(*fake.device, device);
}

}  // namespace hanimcap::pipeline
