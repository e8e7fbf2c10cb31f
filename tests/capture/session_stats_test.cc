// Sequence gaps and timestamp statistics, on hand-made indexes with known answers.
#include "capture/session_stats.h"

#include <cmath>

#include <gtest/gtest.h>

#include "capture/frame.h"

namespace hanimcap::capture {
namespace {

std::vector<RecordInfo> Records(const std::vector<std::pair<uint64_t, int64_t>>& seq_t) {
  std::vector<RecordInfo> r;
  for (const auto& [seq, t] : seq_t) {
    RecordInfo rec;
    rec.seq = seq;
    rec.t_ns = t;
    rec.payload_size = 10;
    r.push_back(rec);
  }
  return r;
}

TEST(SessionStats, GapsAndIntervals) {
  // seq 10, 11, 13, 14, 18 at 0, 10, 30, 40, 80 ms: two gaps (1 and 3 missing), 20 ms steady.
  std::vector<RecordInfo> r =
      Records({{10, 0}, {11, 10'000'000}, {13, 30'000'000}, {14, 40'000'000}, {18, 80'000'000}});
  r[3].flags = kFlagError;
  const StreamStats st = ComputeStreamStats(r);
  EXPECT_EQ(st.frames, 5u);
  EXPECT_EQ(st.payload_bytes, 50u);
  EXPECT_EQ(st.first_seq, 10u);
  EXPECT_EQ(st.last_seq, 18u);
  EXPECT_DOUBLE_EQ(st.duration_s, 0.08);
  EXPECT_DOUBLE_EQ(st.measured_fps, 4 / 0.08);
  ASSERT_EQ(st.gaps.size(), 2u);
  EXPECT_EQ(st.gaps[0].index, 1u);
  EXPECT_EQ(st.gaps[0].after_seq, 11u);
  EXPECT_EQ(st.gaps[0].next_seq, 13u);
  EXPECT_EQ(st.gaps[0].missing, 1u);
  EXPECT_EQ(st.gaps[1].missing, 3u);
  EXPECT_EQ(st.missing_frames, 4u);
  EXPECT_EQ(st.seq_not_increasing, 0u);
  // Intervals 10, 20, 10, 40 ms: mean 20, std sqrt(((10^2 + 0 + 10^2 + 20^2)/4)) = sqrt(150) ms.
  EXPECT_NEAR(st.interval_mean_s, 0.020, 1e-12);
  EXPECT_NEAR(st.interval_min_s, 0.010, 1e-12);
  EXPECT_NEAR(st.interval_max_s, 0.040, 1e-12);
  EXPECT_NEAR(st.interval_std_s, std::sqrt(150.0) * 1e-3, 1e-12);
  EXPECT_EQ(st.error_flagged, 1u);
  EXPECT_EQ(st.time_going_back, 0u);
}

TEST(SessionStats, RestartsAndClockSteps) {
  const StreamStats st = ComputeStreamStats(Records({{5, 100}, {6, 50}, {0, 60}}));
  EXPECT_EQ(st.seq_not_increasing, 1u);
  EXPECT_EQ(st.time_going_back, 1u);
  EXPECT_TRUE(st.gaps.empty());
}

TEST(SessionStats, FewFrames) {
  EXPECT_EQ(ComputeStreamStats({}).frames, 0u);
  const StreamStats one = ComputeStreamStats(Records({{3, 1000}}));
  EXPECT_EQ(one.frames, 1u);
  EXPECT_EQ(one.duration_s, 0);
  EXPECT_EQ(one.measured_fps, 0);
  EXPECT_EQ(one.interval_min_s, 0);
  EXPECT_EQ(one.interval_std_s, 0);
}

}  // namespace
}  // namespace hanimcap::capture
