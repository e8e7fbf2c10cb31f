// The clocks fake cameras (capture/fake_uvc_device.h) run on, one shared by the devices of a test
// or benchmark: simulated for tests, the host's for benchmarks.
#pragma once

#include <cstdint>
#include <mutex>

namespace hanimcap::capture {

// Time as the fake device sees it. Simulated: Now() moves only when someone waits (SleepUntil jumps
// there at once), so tests are exact and fast. Real: CLOCK_MONOTONIC, and waiting really sleeps
// (benchmarks: cameras delivering at their true rate).
class FakeClock {
 public:
  virtual ~FakeClock();
  virtual int64_t Now() = 0;
  virtual void SleepUntil(int64_t t_ns) = 0;
};

class SimulatedClock : public FakeClock {
 public:
  static constexpr int64_t kDefaultStartNs = 1'000'000'000;
  explicit SimulatedClock(int64_t start_ns = kDefaultStartNs) : now_(start_ns) {}
  int64_t Now() override;
  void SleepUntil(int64_t t_ns) override;  // never goes back
  void Advance(int64_t dt_ns);

 private:
  std::mutex mutex_;
  int64_t now_;
};

class RealClock : public FakeClock {
 public:
  int64_t Now() override;
  void SleepUntil(int64_t t_ns) override;
};

}  // namespace hanimcap::capture
