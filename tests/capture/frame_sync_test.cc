// Frame sets across cameras, by both rules: who joins which instant, and the skew stated.
#include "capture/frame_sync.h"

#include <gtest/gtest.h>

namespace hanimcap::capture {
namespace {

using Times = std::vector<std::vector<std::pair<int64_t, int64_t>>>;

TEST(FrameSync, FreeRunningCamerasJoinTheNearestInstantWithTheirSkew) {
  // Camera 0 at 0, 100, 200; camera 1 30 later; camera 2 40 earlier and missing the middle frame.
  const Times times = {{{0, 0}, {100, 1}, {200, 2}}, {{130, 11}, {30, 10}, {230, 12}}, {{-40, 20}, {160, 22}}};
  FrameSyncStats stats;
  const std::vector<FrameSet> sets = GroupFramesByTime(times, 50, &stats);
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets[0].t_ns, 0);
  EXPECT_EQ(sets[0].frames, (std::vector<std::pair<int, int64_t>>{{0, 0}, {1, 10}, {2, 20}}));
  EXPECT_EQ(sets[0].skew_ns, 70);  // -40 .. 30
  EXPECT_EQ(sets[1].frames, (std::vector<std::pair<int, int64_t>>{{0, 1}, {1, 11}}));
  EXPECT_EQ(sets[1].skew_ns, 30);
  EXPECT_EQ(sets[2].frames, (std::vector<std::pair<int, int64_t>>{{0, 2}, {1, 12}, {2, 22}}));
  EXPECT_EQ(sets[2].skew_ns, 70);  // 160 .. 230
  EXPECT_EQ(stats.sets, 3);
  EXPECT_EQ(stats.complete, 2);
  EXPECT_DOUBLE_EQ(stats.mean_skew_ns, (70 + 30 + 70) / 3.0);
  EXPECT_EQ(stats.max_skew_ns, 70);
}

TEST(FrameSync, AFrameTheFirstCameraDroppedStartsASetOfItsOwn) {
  // Camera 0 dropped its frame at 100; camera 1's frame there finds no instant within 20.
  const Times times = {{{0, 0}, {200, 2}}, {{5, 0}, {105, 1}, {205, 2}}};
  FrameSyncStats stats;
  const std::vector<FrameSet> sets = GroupFramesByTime(times, 20, &stats);
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets[1].t_ns, 105);
  EXPECT_EQ(sets[1].frames, (std::vector<std::pair<int, int64_t>>{{1, 1}}));
  EXPECT_EQ(sets[1].skew_ns, 0);
  EXPECT_EQ(stats.complete, 2);
  EXPECT_DOUBLE_EQ(stats.mean_skew_ns, 5);  // the single-frame set says nothing about skew
}

TEST(FrameSync, TwoFramesOfOneCameraNeverShareASet) {
  // Camera 1's frames at 90 and 110 both lie within 20 of camera 0's 100: the nearer joins.
  const Times times = {{{100, 0}}, {{90, 0}, {108, 1}}};
  const std::vector<FrameSet> sets = GroupFramesByTime(times, 20);
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0].t_ns, 90);
  EXPECT_EQ(sets[0].frames, (std::vector<std::pair<int, int64_t>>{{1, 0}}));
  EXPECT_EQ(sets[1].frames, (std::vector<std::pair<int, int64_t>>{{0, 0}, {1, 1}}));
  EXPECT_EQ(sets[1].skew_ns, 8);
}

using Frames = std::vector<std::pair<int, int64_t>>;

// One set's instant, its (camera, id) frames and its skew.
void ExpectSet(const FrameSet& set, int64_t t_ns, const Frames& frames, int64_t skew_ns) {
  EXPECT_EQ(set.t_ns, t_ns);
  EXPECT_EQ(set.frames, frames);
  EXPECT_EQ(set.skew_ns, skew_ns);
}

TEST(FrameSync, AFrameJoinsTheNearestInstantOnEitherSideOfTheFirstCamerasFrame) {
  // Camera 1 at 0 and camera 2 at 20 are both within 16 of camera 0's 10: one set, 20 wide.
  const Times times = {{{10, 0}}, {{0, 0}}, {{20, 0}}};
  FrameSyncStats stats;
  const std::vector<FrameSet> sets = GroupFramesByTime(times, 16, &stats);
  ASSERT_EQ(sets.size(), 1u);
  ExpectSet(sets[0], 10, {{0, 0}, {1, 0}, {2, 0}}, 20);
  EXPECT_EQ(stats.complete, 1);
}

TEST(FrameSync, OfTwoFramesOfOneCameraTheNearerJoinsAndTheOtherStartsASet) {
  // Camera 1's frames at 90 and 108 both lie within 20 of camera 0's 100: 108 is nearer.
  const Times times = {{{100, 0}}, {{90, 0}, {108, 1}}};
  const std::vector<FrameSet> sets = GroupFramesByTime(times, 20);
  ASSERT_EQ(sets.size(), 2u);
  ExpectSet(sets[0], 90, {{1, 0}}, 0);
  ExpectSet(sets[1], 100, {{0, 0}, {1, 1}}, 8);
}

}  // namespace
}  // namespace hanimcap::capture
