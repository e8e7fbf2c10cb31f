// GroupObservations on hand-made detections: cameras with their own clocks and jitter, a dropped
// frame, an undecoded frame, tags and cameras the solver does not know.
#include "solve/instant_observations.h"

#include <algorithm>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "tests/option_check_util.h"

namespace hanimcap {
namespace {

constexpr int64_t kPeriod = 33'333'333;  // 30 fps
constexpr int64_t kClockStart = 10'000'000'000'000;

calib::Rig ThreeCameraRig() {
  calib::Rig rig;
  for (const char* name : {"front", "left", "right"}) {
    calib::RigCamera c;
    c.camera.name = name;
    rig.cameras.push_back(c);
  }
  return rig;
}

hanim::MarkerSet TwoTags() {
  hanim::MarkerSet m;
  m.tags.resize(2);
  m.tags[0].id = 7;
  m.tags[1].id = 3;
  return m;
}

// A frame of `camera` at true instant k, stamped by a clock `offset` ahead of true time plus
// `jitter`, seeing tags `ids` (corner 0 of tag i at (100 * camera + i, k), so the test can tell
// sightings apart).
capture::FrameDetections Frame(int camera, int k, int64_t offset, int64_t jitter, const std::vector<int>& ids) {
  capture::FrameDetections d;
  d.camera = camera;
  d.seq = static_cast<uint64_t>(k);
  d.t_ns = kClockStart + k * kPeriod + offset + jitter;
  for (int id : ids) {
    capture::TagObservation t;
    t.camera = camera;
    t.id = id;
    t.corners[0] = Eigen::Vector2d(100 * camera + id, k);
    for (auto& cov : t.corner_cov) cov = Eigen::Matrix2d::Identity() * 0.01;
    d.tags.push_back(t);
  }
  return d;
}

// Session cameras in another order than the rig's: 0 = "left", 1 = "front", 2 = "ceiling" (not in
// the rig). Clock offsets of 40 ms between "front" and "left", more than the tolerance (16.7 ms).
const std::vector<std::string> kSessionCameras = {"left", "front", "ceiling"};
constexpr int64_t kLeftOffset = -25'000'000, kFrontOffset = 15'000'000;
// What AlignClocks would find: host - device, with the host 25 ms behind true time.
const std::vector<int64_t> kShifts = {25'000'000 - kLeftOffset, 25'000'000 - kFrontOffset, 0};

TEST(GroupObservations, MatchesCamerasByShiftedTimeDespiteJitterDropsAndStrangers) {
  std::vector<capture::FrameDetections> detections;
  const int64_t jitter[5] = {300'000, -250'000, 120'000, -310'000, 50'000};  // as the renderer's N(0, 0.3 ms)
  for (int k = 0; k < 5; ++k) {
    detections.push_back(Frame(1, k, kFrontOffset, jitter[k], {3, 7}));
    if (k != 2)
      detections.push_back(
          Frame(0, k, kLeftOffset, -jitter[4 - k], k == 3 ? std::vector<int>{7, 99} : std::vector<int>{7}));
    detections.push_back(Frame(2, k, 0, 0, {3, 7}));
  }
  std::shuffle(detections.begin(), detections.end(), std::mt19937(4));
  solve::GroupingOptions options;
  options.clock_shift_ns = kShifts;
  options.interpolate_to_instant = false;  // the corners say which frame joined (tested below)
  solve::GroupingStats stats;
  const auto frames =
      solve::GroupObservations(detections, kSessionCameras, ThreeCameraRig(), TwoTags(), options, &stats);

  ASSERT_EQ(frames.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const solve::InstantObservations& f = frames[k];
    EXPECT_EQ(f.instant, k);
    // On the reference camera's ("front", the rig's first) own clock.
    EXPECT_EQ(f.t_ns, kClockStart + k * kPeriod + kFrontOffset + jitter[k]);
    ASSERT_EQ(f.sightings.size(), k == 2 ? 2u : 3u) << "frame " << k;
    // Sorted by (rig camera, marker index): front's tag 7 (index 0), tag 3 (index 1), then left's tag 7.
    EXPECT_EQ(f.sightings[0].rig_camera, 0);
    EXPECT_EQ(f.sightings[0].tag, 0);
    EXPECT_EQ(f.sightings[0].corners[0], Eigen::Vector2d(107, k));
    EXPECT_EQ(f.sightings[1].rig_camera, 0);
    EXPECT_EQ(f.sightings[1].tag, 1);
    EXPECT_EQ(f.sightings[1].corners[0], Eigen::Vector2d(103, k));
    EXPECT_EQ(f.sightings[1].corner_cov[2], Eigen::Matrix2d::Identity() * 0.01);
    if (k != 2) {
      EXPECT_EQ(f.sightings[2].rig_camera, 1);
      EXPECT_EQ(f.sightings[2].tag, 0);
      EXPECT_EQ(f.sightings[2].corners[0], Eigen::Vector2d(7, k)) << "left's own frame k, not a neighbour";
    }
  }
  EXPECT_EQ(stats.frames, 5);
  EXPECT_EQ(stats.sightings, 4 * 3 + 2);
  EXPECT_EQ(stats.unknown_tags, 1);
  EXPECT_EQ(stats.unknown_cameras, 10);  // two tags in each of the ceiling camera's five frames
}

TEST(GroupObservations, WithoutTheClockShiftsTheOffsetCamerasFallApart) {
  std::vector<capture::FrameDetections> detections;
  for (int k = 0; k < 3; ++k) {
    detections.push_back(Frame(1, k, kFrontOffset, 0, {3}));
    detections.push_back(Frame(0, k, kLeftOffset, 0, {7}));
  }
  solve::GroupingOptions options;
  options.interpolate_to_instant = false;
  const auto frames = solve::GroupObservations(detections, kSessionCameras, ThreeCameraRig(), TwoTags(), options);
  // On the raw clocks left's frame k is 6.7 ms from front's frame k - 1 and 40 ms from its own, so
  // it joins the wrong instant: left 0 alone, front 0 + left 1, front 1 + left 2, front 2 alone.
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].sightings.size(), 1u);
  ASSERT_EQ(frames[1].sightings.size(), 2u);
  EXPECT_EQ(frames[1].sightings[0].corners[0], Eigen::Vector2d(103, 0));
  EXPECT_EQ(frames[1].sightings[1].corners[0], Eigen::Vector2d(7, 1));
  EXPECT_EQ(frames[3].sightings.size(), 1u);
}

TEST(GroupObservations, SightingsOfFreeRunningCamerasAreMovedToTheirInstantsTime) {
  // Left exposes 10 ms after front (free-running); its tag moves 1 px per frame (33.3 ms) downward,
  // 3 px per frame rightward in frame 2 -> 3 (a change of speed), and it dropped frame 4.
  std::vector<capture::FrameDetections> detections;
  for (int k = 0; k < 4; ++k) {
    detections.push_back(Frame(1, k, 0, 0, {3}));
    detections.push_back(Frame(0, k, 10'000'000, 0, {7}));
    if (k == 3) detections.back().tags[0].corners[0].x() += 3;
  }
  detections.push_back(Frame(1, 4, 0, 0, {3}));
  solve::GroupingStats stats;
  const auto frames = solve::GroupObservations(detections, kSessionCameras, ThreeCameraRig(), TwoTags(), {}, &stats);
  ASSERT_EQ(frames.size(), 5u);
  const double f = 10e6 / kPeriod;  // the share of a frame left is late
  for (int k = 0; k < 4; ++k) {
    ASSERT_EQ(frames[k].sightings.size(), 2u) << k;
    const Eigen::Vector2d& left = frames[k].sightings[1].corners[0];
    // Back along the motion towards its previous frame (frame 0: none before, so from the next).
    EXPECT_NEAR(left.y(), k - f, 1e-9) << k;
    EXPECT_NEAR(left.x(), k == 3 ? 10 - 3 * f : 7, 1e-9) << k;
    EXPECT_EQ(frames[k].sightings[0].corners[0], Eigen::Vector2d(103, k)) << "the reference camera stays";
  }
  EXPECT_EQ(stats.interpolated, 4);
  // Off: each camera's own corners.
  solve::GroupingOptions off;
  off.interpolate_to_instant = false;
  const auto raw = solve::GroupObservations(detections, kSessionCameras, ThreeCameraRig(), TwoTags(), off);
  EXPECT_EQ(raw[1].sightings[1].corners[0], Eigen::Vector2d(7, 1));
}

TEST(GroupObservations, AFrameTheReferenceDroppedStillMakesAnInstant) {
  std::vector<capture::FrameDetections> detections = {
      Frame(1, 0, kFrontOffset, 0, {3}), Frame(0, 0, kLeftOffset, 0, {7}),
      /* front dropped frame 1 */ Frame(0, 1, kLeftOffset, 0, {7}), Frame(1, 2, kFrontOffset, 0, {3}),
      Frame(0, 2, kLeftOffset, 0, {7})};
  solve::GroupingOptions options;
  options.clock_shift_ns = kShifts;
  const auto frames = solve::GroupObservations(detections, kSessionCameras, ThreeCameraRig(), TwoTags(), options);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[1].instant, 1);
  // Left's timestamp moved onto front's clock: the true instant as front would have stamped it.
  EXPECT_EQ(frames[1].t_ns, kClockStart + kPeriod + kFrontOffset);
  ASSERT_EQ(frames[1].sightings.size(), 1u);
  EXPECT_EQ(frames[1].sightings[0].rig_camera, 1);
  EXPECT_EQ(frames[0].sightings.size(), 2u);
  EXPECT_EQ(frames[2].sightings.size(), 2u);
}

TEST(GroupObservations, OnlyTheNearestOfTwoFramesJoinsAnInstant) {
  // Left runs at twice the rate: its frames 1 and 3 are 16.7 ms from a front frame whose instant
  // already holds a nearer left frame (0 ms away), so they make instants of their own.
  std::vector<capture::FrameDetections> detections = {Frame(1, 0, 0, 0, {3}), Frame(1, 1, 0, 0, {3})};
  for (int k = 0; k < 4; ++k) {
    capture::FrameDetections d = Frame(0, 0, 0, 0, {7});
    d.t_ns = kClockStart + k * kPeriod / 2;
    d.tags[0].corners[0].y() = k;
    detections.push_back(d);
  }
  solve::GroupingOptions options;
  options.sync_tolerance_ns = 20'000'000;
  const auto frames = solve::GroupObservations(detections, kSessionCameras, ThreeCameraRig(), TwoTags(), options);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].sightings.size(), 2u);
  EXPECT_EQ(frames[0].sightings[1].corners[0].y(), 0);
  EXPECT_EQ(frames[1].sightings.size(), 1u);
  EXPECT_EQ(frames[2].t_ns, kClockStart + kPeriod);
  ASSERT_EQ(frames[2].sightings.size(), 2u);
  EXPECT_EQ(frames[2].sightings[1].corners[0].y(), 2);
  EXPECT_EQ(frames[3].sightings.size(), 1u);
}

TEST(GroupObservations, UndecodedFramesMarkTheirInstantWithoutSightings) {
  capture::FrameDetections bad = Frame(1, 1, 0, 0, {3});
  bad.decoded = false;
  bad.error = "truncated JPEG";
  const std::vector<capture::FrameDetections> detections = {Frame(1, 0, 0, 0, {3}), bad};
  solve::GroupingStats stats;
  const auto frames = solve::GroupObservations(detections, kSessionCameras, ThreeCameraRig(), TwoTags(), {}, &stats);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].sightings.size(), 0u);
  EXPECT_EQ(stats.sightings, 1);
}

TEST(GroupObservations, RejectsInconsistentInput) {
  solve::GroupingOptions options;
  options.clock_shift_ns = {0, 0};
  EXPECT_THROW(
      solve::GroupObservations({Frame(1, 0, 0, 0, {3})}, kSessionCameras, ThreeCameraRig(), TwoTags(), options),
      std::invalid_argument);
  EXPECT_THROW(solve::GroupObservations({Frame(3, 0, 0, 0, {3})}, kSessionCameras, ThreeCameraRig(), TwoTags()),
               std::invalid_argument);
  EXPECT_TRUE(solve::GroupObservations({}, kSessionCameras, ThreeCameraRig(), TwoTags()).empty());
}

TEST(GroupingOptions, CheckNamesTheFieldOfABadValue) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(solve::GroupingOptions{}), "");
  EXPECT_EQ(CheckMessageWith<solve::GroupingOptions>([](auto& o) { o.sync_tolerance_ns = -1; }),
            "GroupingOptions::sync_tolerance_ns = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<solve::GroupingOptions>([](auto& o) { o.min_interpolation_dt_ns = -1; }),
            "GroupingOptions::min_interpolation_dt_ns = -1: must not be negative");
}

TEST(GroupObservations, RefusesOptionsThatFailTheirCheck) {
  solve::GroupingOptions options;
  options.sync_tolerance_ns = -1;
  EXPECT_THROW(solve::GroupObservations({}, kSessionCameras, ThreeCameraRig(), TwoTags(), options),
               std::invalid_argument);
  EXPECT_THROW(solve::GroupInstants({}, kSessionCameras, ThreeCameraRig(), options), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
