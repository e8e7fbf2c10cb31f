#include "capture/clock_alignment.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace hanimcap::capture {
namespace {

Frame At(int64_t device, int64_t host) {
  Frame f;
  f.t_ns = device;
  f.host_t_ns = host;
  return f;
}

// The running median after every frame is the median of everything so far (the upper one of an
// even count), as a sort would give it: a live solve reads it frame by frame.
TEST(ClockAlignment, TheShiftIsTheRunningMedianOfHostMinusDevice) {
  ClockAlignment clocks(2);
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int64_t> latency(1'000'000, 9'000'000);
  std::vector<int64_t> seen;
  for (int k = 0; k < 200; ++k) {
    const int64_t device = 33'333'333LL * k, host = device + 40'000'000 + latency(rng);
    clocks.Add(0, At(device, host));
    seen.push_back(host - device);
    std::vector<int64_t> sorted = seen;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(clocks.Shift(0), sorted[sorted.size() / 2]) << k;
  }
  EXPECT_EQ(clocks.Shift(1), 0);  // no frame
  clocks.Add(1, At(100, 0));      // no host timestamp: says nothing
  EXPECT_EQ(clocks.Shifts(), (std::vector<int64_t>{clocks.Shift(0), 0}));
  EXPECT_THROW(clocks.Add(2, At(0, 1)), std::out_of_range);
}

}  // namespace
}  // namespace hanimcap::capture
