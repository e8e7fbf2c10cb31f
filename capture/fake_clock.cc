#include "capture/fake_clock.h"

#include <time.h>

#include <algorithm>
#include <cerrno>

namespace hanimcap::capture {

FakeClock::~FakeClock() = default;

int64_t SimulatedClock::Now() {
  std::lock_guard<std::mutex> lock(mutex_);
  return now_;
}

void SimulatedClock::SleepUntil(int64_t t_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  now_ = std::max(now_, t_ns);
}

void SimulatedClock::Advance(int64_t dt_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  now_ += std::max<int64_t>(dt_ns, 0);
}

int64_t RealClock::Now() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void RealClock::SleepUntil(int64_t t_ns) {
  const timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace hanimcap::capture
