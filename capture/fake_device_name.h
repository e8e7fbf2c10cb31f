// The `fake:` device names the command line accepts, so that `hanimcap record` and `live` run on
// fake cameras too: which names are fakes, and the fake camera (configuration, clock) a name asks for.
#pragma once

#include <string>

#include "capture/fake_uvc_config.h"

namespace hanimcap::capture {

// The names:
//   fake:pattern[,key=value...]           DefaultFakeConfig's test pattern
//   fake:SESSION@CAMERA[,key=value...]    FakeConfigFromSession
// keys: clock=real|sim (default real; sim: simulated time that moves only when the camera's
// consumer waits, so what is recorded does not depend on the machine's speed), drop=S1:S2:..., error=..., truncate=...
// (sequence numbers), unplug_at=N, busy, no_bandwidth, slow_consumer_ms=X, drift_ppm=X, jitter_us=X (timestamp),
// offset_ms=X (timestamp), latency_ms=X, seed=N.
bool IsFakeDeviceName(const std::string& device);  // starts with "fake:"
struct FakeDeviceSpec {
  FakeUvcConfig config;  // config.path = the whole name
  bool simulated_clock = false;
  // SESSION@CAMERA: a recording of synchronised cameras, to be given a frame epoch shared by every
  // such fake (FakeTiming::frame_epoch_ns).
  bool plays_recording = false;
};
// Throws std::invalid_argument naming the bad part and the keys there are.
FakeDeviceSpec ParseFakeDeviceName(const std::string& device);

}  // namespace hanimcap::capture
