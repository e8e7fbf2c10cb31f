#include "capture/tag_tracker.h"

#include <chrono>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/capture/tag_test_util.h"
#include "tests/option_check_util.h"

namespace hanimcap::capture {
namespace {

using tag_test::Score;

// 640x480 at 1.6 m: the upper body with tags of 16-35 px (see tag_detector_test.cc).
calib::RigCamera SmallCamera() { return tag_test::Camera(640, 480, 600, {0.3, 1.2, 1.6}, {0, 1.0, 0}); }

Frame MakeFrame(uint64_t seq, const cv::Mat& gray) {
  Frame f;
  f.camera = 1;
  f.seq = seq;
  f.t_ns = static_cast<int64_t>(seq) * 33'333'333;
  f.gray = gray;
  return f;
}

std::vector<tag_test::RenderedFrame> RenderSequence(const calib::RigCamera& camera, const std::string& motion,
                                                    int frames, int step) {
  tag_test::Scene scene(camera);
  std::vector<tag_test::RenderedFrame> out;
  for (int i = 0; i < frames; ++i) out.push_back(scene.Render({tag_test::MotionPose(motion, i * step)}));
  return out;
}

struct TrackRun {
  Score score;
  double ms_full = 0, ms_tracked = 0;  // totals over the frames with and without a full search
  int full_frames = 0, tracked_frames = 0;
  TagTrackerStats stats;
  double MsPerFrame() const { return (ms_full + ms_tracked) / (full_frames + tracked_frames); }
};

TrackRun Track(const std::vector<tag_test::RenderedFrame>& frames, const TagTrackerOptions& options) {
  TagTracker tracker(options);
  TrackRun run;
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const FrameDetections d = tracker.Process(MakeFrame(i, frames[i].gray));
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    (d.full_search ? run.ms_full : run.ms_tracked) += ms;
    ++(d.full_search ? run.full_frames : run.tracked_frames);
    EXPECT_TRUE(d.decoded);
    EXPECT_EQ(d.seq, i);
    for (const TagObservation& t : d.tags) EXPECT_EQ(t.seq, i);
    run.score.Add(frames[i], d.tags);
  }
  run.stats = tracker.stats();
  return run;
}

void Print(const char* what, const TrackRun& r) {
  std::printf(
      "%s: %d/%d visible found, %d wrong, RMS %.3f px, bias (%.3f, %.3f); %.2f ms/frame (%d full frames %.2f ms, %d "
      "tracked %.2f ms); %d tracked, %d/%d region searches found, %d lost\n",
      what, r.score.found, r.score.visible, r.score.wrong, r.score.Rms(), r.score.Bias().x(), r.score.Bias().y(),
      r.MsPerFrame(), r.full_frames, r.full_frames ? r.ms_full / r.full_frames : 0, r.tracked_frames,
      r.tracked_frames ? r.ms_tracked / r.tracked_frames : 0, r.stats.tracked, r.stats.region_found,
      r.stats.region_searches, r.stats.lost);
}

TEST(TagTrackerTest, UndecodedFrameLeavesTheTracks) {
  const tag_test::RenderedFrame f = tag_test::Render(SmallCamera(), {tag_test::MotionPose("hold", 0)});
  TagTracker tracker;
  const FrameDetections first = tracker.Process(MakeFrame(0, f.gray));
  ASSERT_GE(first.tags.size(), 6u);
  EXPECT_TRUE(first.full_search);

  Frame broken = MakeFrame(1, cv::Mat());
  broken.flags = kFlagDecodeError;
  const FrameDetections none = tracker.Process(broken);
  EXPECT_FALSE(none.decoded);
  EXPECT_FALSE(none.error.empty());
  EXPECT_TRUE(none.tags.empty());
  EXPECT_EQ(none.seq, 1u);

  const FrameDetections next = tracker.Process(MakeFrame(2, f.gray));
  EXPECT_FALSE(next.full_search);
  ASSERT_EQ(next.tags.size(), first.tags.size());
  for (size_t i = 0; i < next.tags.size(); ++i) {
    EXPECT_EQ(next.tags[i].id, first.tags[i].id);
    EXPECT_TRUE(next.tags[i].tracked);
    // The same image: the refinement from the prediction lands where the detection's did (measured
    // 1e-4 px). A tag kept with apriltag's corners is found again by a region search, whose quad
    // differs as apriltag's threshold tiles fall differently there (measured up to 0.19 px).
    EXPECT_EQ(next.tags[i].unrefined, first.tags[i].unrefined);
    const double tolerance_px = first.tags[i].unrefined == RefineFailure::kNone ? 0.01 : 0.25;
    for (int k = 0; k < 4; ++k)
      EXPECT_LT((next.tags[i].corners[k] - first.tags[i].corners[k]).norm(), tolerance_px) << next.tags[i].id;
  }
  EXPECT_EQ(tracker.stats().frames, 3);
  EXPECT_EQ(tracker.stats().full_searches, 1);
  EXPECT_THROW(tracker.Process(MakeFrame(2, f.gray)), std::invalid_argument);
}

// Dropped frames count in the search schedule and in the tracks' ages: after a gap of
// global_search_every frames the whole image is searched and every old track is gone, as in a
// session that keeps only the frames in which a calibration board is held still.
TEST(TagTrackerTest, AGapInTheFramesCountsInTheSchedule) {
  const tag_test::RenderedFrame f = tag_test::Render(SmallCamera(), {tag_test::MotionPose("hold", 0)});
  const TagTrackerOptions options;
  TagTracker tracker(options);
  ASSERT_TRUE(tracker.Process(MakeFrame(0, f.gray)).full_search);
  EXPECT_FALSE(tracker.Process(MakeFrame(1, f.gray)).full_search);
  // Frames 2 to full_search_every - 1 dropped: the subject's search is due.
  const uint64_t subject_due = 1 + options.full_search_every;
  EXPECT_TRUE(tracker.Process(MakeFrame(subject_due, f.gray)).full_search);
  EXPECT_EQ(tracker.stats().global_searches, 1);
  EXPECT_EQ(tracker.stats().lost, 0);
  const uint64_t late = subject_due + options.lost_after + 1;
  const FrameDetections after_gap = tracker.Process(MakeFrame(late, f.gray));
  EXPECT_TRUE(after_gap.full_search);
  EXPECT_EQ(tracker.stats().global_searches, 2);  // no track left: the whole image
  EXPECT_EQ(tracker.stats().lost, static_cast<int>(after_gap.tags.size()));
  for (const TagObservation& t : after_gap.tags) EXPECT_FALSE(t.tracked);
}

// The same frames through a tracker searching every frame and one tracking (the defaults), both
// printed.
std::pair<TrackRun, TrackRun> FullAndTracked(const std::vector<tag_test::RenderedFrame>& frames,
                                             const std::string& what) {
  TagTrackerOptions full_options;
  full_options.tracking = false;
  std::pair<TrackRun, TrackRun> runs{Track(frames, full_options), Track(frames, {})};
  Print((what + ", full detection").c_str(), runs.first);
  Print((what + ", tracked").c_str(), runs.second);
  return runs;
}

// A walk at 30 fps: tracking finds what full-frame detection finds, as accurately, for less.
// Measured: 259 of the 260 tags full detection finds (the synthetic walk's tags change velocity by
// up to 8 px/frame, beyond the 3 px the refinement searches, so some need a region search); corner
// RMS 0.044 px against 0.043; 11 of the 24 frames searched (every 4th, and when too few followed).
TEST(TagTrackerTest, TrackedNearlyEqualsFullDetectionOnAWalk) {
  const auto [full, tracked] = FullAndTracked(RenderSequence(SmallCamera(), "walk", 24, 1), "walk");
  EXPECT_EQ(full.full_frames, 24);
  EXPECT_GE(full.score.visible, 24 * 6);
  EXPECT_GE(tracked.score.found, full.score.found - 2);
  EXPECT_EQ(tracked.score.wrong, 0);
  EXPECT_LT(tracked.score.Rms(), full.score.Rms() * 1.2);
  // The work saved, counted rather than timed (a test must not depend on the machine's load): half
  // the frames or fewer searched in full. The time it saves is bench detect's to measure (here 0.97
  // ms a followed frame against 4.08 a searched one).
  EXPECT_LE(tracked.full_frames, 24 / 2);
}

// Range of motion at 7.5 fps (every 4th frame): one joint at a time swings, so its tags jump
// between frames. Measured: 159 of the 159 tags full detection finds, the same corner RMS
// (0.049 px), 1.7 ms/frame against 3.4.
TEST(TagTrackerTest, FastMotionRecovers) {
  const auto [full, tracked] = FullAndTracked(RenderSequence(SmallCamera(), "rom", 20, 4), "rom at 7.5 fps");
  EXPECT_GE(tracked.score.found, full.score.found - 2);
  EXPECT_EQ(tracked.score.wrong, 0);
  EXPECT_LT(tracked.score.Rms(), full.score.Rms() * 1.2);
  EXPECT_LE(tracked.full_frames, 20 * 3 / 4);  // measured 11 of the 20 frames searched in full
}

// The camera panning 16 px per frame across a wide frame (640x360 crops of one 1280x720 render):
// tags enter on the right and leave on the left. A tag entering the view far from the followed ones
// appears by the next search of the whole image, a tag leaving is dropped, and no id is ever wrong.
TEST(TagTrackerTest, TagsEnteringAndLeavingThePanningView) {
  const tag_test::RenderedFrame wide = tag_test::Render(tag_test::FrontCamera(), {tag_test::MotionPose("hold", 0)});
  const int width = 640, height = 360, y0 = 120, step = 16, n = 40;
  TagTrackerOptions options;
  TagTracker tracker(options);
  TagDetector detector(options.detector);
  std::map<int, int> found_by_full_since;  // id -> first frame of its current run of full-frame detections
  int late = 0, wrong = 0, appeared = 0;
  for (int i = 0; i < n; ++i) {
    const int x0 = i * step;
    const cv::Mat view = wide.gray(cv::Rect(x0, y0, width, height));
    const FrameDetections d = tracker.Process(MakeFrame(i, view));
    FrameDetections reference;
    detector.Detect(view, &reference);
    std::map<int, int> still;
    for (const TagObservation& r : reference.tags) {
      const auto it = found_by_full_since.find(r.id);
      still[r.id] = it == found_by_full_since.end() ? i : it->second;
      appeared += it == found_by_full_since.end() && i > 0;
    }
    found_by_full_since = std::move(still);
    std::set<int> reported;
    for (const TagObservation& t : d.tags) {
      reported.insert(t.id);
      const tag_test::TrueTag* truth = wide.Find(t.id);
      bool right = truth != nullptr;
      for (int k = 0; right && k < 4; ++k)
        right = (t.corners[k] + Eigen::Vector2d(x0, y0) - truth->corners[k]).norm() < 1.0;
      wrong += !right;
    }
    for (const auto& [id, since] : found_by_full_since) {
      if (i - since >= options.global_search_every && !reported.count(id)) {
        ++late;
        std::printf("frame %d: tag %d, detectable since frame %d, not reported\n", i, id, since);
      }
    }
  }
  std::printf("panning: %d tags appeared, %d tracks lost, %d full searches in %d frames\n", appeared,
              tracker.stats().lost, tracker.stats().full_searches, n);
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(late, 0);
  EXPECT_GE(appeared, 5);
  EXPECT_GE(tracker.stats().lost, 1);  // measured 1 (a track is held for lost_after = 6 frames)
}

TEST(TagTrackerOptionsCheck, RefusesEachBadValueByName) {
  using test_util::CheckMessage;
  EXPECT_EQ(CheckMessage(TagTrackerOptions{}), "");
  TagTrackerOptions options;
  options.full_search_every = 0;
  EXPECT_EQ(CheckMessage(options), "TagTrackerOptions::full_search_every = 0: must be at least 1");
  options = {};
  options.subject_margin = -0.1;
  EXPECT_EQ(CheckMessage(options), "TagTrackerOptions::subject_margin = -0.1: must be at least 0");
  options = {};
  options.global_search_every = 0;
  EXPECT_EQ(CheckMessage(options), "TagTrackerOptions::global_search_every = 0: must be at least 1");
  options = {};
  options.track_search_px = 0;
  EXPECT_EQ(CheckMessage(options),
            "TagTrackerOptions::track_search_px = 0: must be a positive, finite number of pixels");
  options = {};
  options.region_growth = -1;
  EXPECT_EQ(CheckMessage(options), "TagTrackerOptions::region_growth = -1: must be at least 0");
  options.region_growth = 0;  // the predicted box itself, plus track_search_px
  EXPECT_EQ(CheckMessage(options), "");
  options = {};
  options.lost_after = 0;
  EXPECT_EQ(CheckMessage(options), "TagTrackerOptions::lost_after = 0: must be at least 1");
  options = {};
  options.detector.quad_decimate = 0.5;  // the nested detector's options are checked too
  EXPECT_EQ(CheckMessage(options),
            "TagDetectorOptions::quad_decimate = 0.5: must be at least 1 (1: no decimation) and finite");
}

TEST(TagTrackerOptionsCheck, TheTrackerNamesTheBadField) {
  TagTrackerOptions options;
  options.lost_after = 0;
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] { TagTracker tracker(options); }),
            "TagTrackerOptions::lost_after = 0: must be at least 1");
}

}  // namespace
}  // namespace hanimcap::capture
