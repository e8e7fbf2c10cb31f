// The live solve on the bundled recording walk3 (3 x 1280x720 MJPEG, 30 fps, a rendered walk with
// its truth), its frames pushed as capture threads would push them.
#include "pipeline/live_solve.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "calib/rig.h"
#include "capture/gray_decoder.h"
#include "capture/session_reader.h"
#include "hanim/motion_json.h"
#include "hanim/subject.h"
#include "pipeline/session_solve.h"
#include "solve/metrics.h"
#include "tests/walk3_frames.h"

namespace hanimcap::pipeline {
namespace {

using test_util::kWalk3;
using test_util::ReadWalk3;
using test_util::TruthRig;
using test_util::TruthSubject;
using test_util::Walk3Frames;

// One thread per camera, each pushing its frames in recorded order: as fast as it can, or `paced` as
// the cameras delivered them (by their host timestamps).
void PushAll(LiveSolver* live, const Walk3Frames& r, bool paced = false) {
  int64_t first_host = r.frames[0][0].host_t_ns;
  for (const auto& frames : r.frames) first_host = std::min(first_host, frames.front().host_t_ns);
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (size_t c = 0; c < r.frames.size(); ++c)
    threads.emplace_back([&, c] {
      for (const capture::Frame& f : r.frames[c]) {
        if (paced) std::this_thread::sleep_until(start + std::chrono::nanoseconds(f.host_t_ns - first_host));
        live->Push(static_cast<int>(c), f);
      }
    });
  for (std::thread& t : threads) t.join();
}

int FrameCount(const Walk3Frames& r) {
  int n = 0;
  for (const auto& frames : r.frames) n += static_cast<int>(frames.size());
  return n;
}

solve::MotionError Score(const hanim::Subject& subject, const hanim::Motion& motion) {
  std::ifstream in(kWalk3 + "/truth/motion.json");
  const hanim::Motion truth = hanim::ReadMotionJson(in, "truth/motion.json");
  const hanim::Body body = hanim::MakeBody(subject);
  return solve::EvaluateMotion(body, truth, body, motion);
}

TEST(LiveSolver, SolvesAsTheOfflineSolveOfTheSameFrames) {
  constexpr double kSeconds = 1.0;  // 31 frames per camera
  const Walk3Frames r = ReadWalk3(kSeconds);
  const hanim::Subject subject = TruthSubject();

  LiveSolveOptions options;
  options.queue_depth = 64;  // holds every frame: nothing skipped, so the figures compare
  options.max_wait_s = 600;  // and every instant waits for all its cameras, however slow the machine
  const auto t0 = std::chrono::steady_clock::now();
  LiveSolver live(TruthRig(), subject, r.cameras, options);
  PushAll(&live, r, true);
  const solve::MotionSolution online = live.Finish();
  const double live_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const LiveStats st = live.stats();

  // The offline solve of the same frames: the session's detections cut at the same time.
  SessionDetections detections = DetectSessionTags(kWalk3, MarkerFamily(subject.markers, "walk3"), 1, {});
  std::vector<capture::FrameDetections> kept;
  for (const capture::FrameDetections& d : detections.detections)
    if (d.t_ns <= r.frames[d.camera].back().t_ns) kept.push_back(d);
  detections.detections = kept;
  SessionSolveOptions offline_options;
  offline_options.rig_file = kWalk3 + "/truth/rig.yaml";
  offline_options.subject_file = kWalk3 + "/truth/subject.yaml";
  const SessionSolve offline = SolveDetections(kWalk3, detections, offline_options);

  const solve::MotionError e_live = Score(subject, online.motion);
  const solve::MotionError e_offline = Score(subject, offline.solution.motion);
  std::printf(
      "live: %d pushed, %d skipped, %d late, %d instants (%d solved); detect %.1f ms/frame, solve %.2f ms/instant, "
      "latency mean %.0f max %.0f ms, rms %.3f px; %.2f s wall\n",
      st.pushed, st.skipped, st.late, st.instants, st.solved, st.detect_ms_per_frame, st.solve_ms_per_frame,
      st.latency_ms, st.max_latency_ms, st.rms_px, live_s);
  std::printf("MPJPE live %.3f mm, offline %.3f mm (%d and %d frames); rms live %.4f offline %.4f px\n",
              e_live.mpjpe_mm, e_offline.mpjpe_mm, e_live.frames, e_offline.frames, online.summary.rms_px,
              offline.solution.summary.rms_px);

  EXPECT_EQ(st.pushed, FrameCount(r));
  EXPECT_EQ(st.skipped, 0);
  EXPECT_EQ(st.late, 0);
  EXPECT_EQ(st.detected, FrameCount(r));
  // The online grouping forms the offline instants, with the same detected sightings. The predicted
  // ones are searched in the same frames, from poses that differ by the instants' times (below): a
  // tag at the edge of a threshold may go either way.
  ASSERT_EQ(online.frames.size(), offline.instants.size());
  EXPECT_EQ(st.instants, static_cast<int>(offline.instants.size()));
  EXPECT_EQ(online.summary.frames, st.instants);
  int predicted_online = 0, predicted_offline = 0;
  for (size_t i = 0; i < offline.instants.size(); ++i) {
    const solve::SolvedFrame &a = online.frames[i], &b = offline.solution.frames[i];
    EXPECT_EQ(a.stats.sightings - a.predicted.size(), b.stats.sightings - b.predicted.size()) << i;
    EXPECT_EQ(a.status, b.status) << i;
    predicted_online += static_cast<int>(a.predicted.size());
    predicted_offline += static_cast<int>(b.predicted.size());
  }
  EXPECT_GT(predicted_offline, 0);
  EXPECT_NEAR(predicted_online, predicted_offline, 0.02 * predicted_offline);
  EXPECT_EQ(st.predicted_kept, predicted_online);
  EXPECT_EQ(e_live.frames, e_offline.frames);
  // Same instants and sightings, the same causal pass (no instant is bridged, so SolveMotion's
  // interpolation changes nothing); what differs is each instant's time: the host clock through the
  // running median of the clock shift, against the reference camera's device clock shifted by the
  // whole session's median. The times move the constant-velocity prediction, which is the solve's
  // start and its weak prior's centre. Measured: MPJPE 4.482 mm both; RMS 0.1777 px both.
  EXPECT_NEAR(e_live.mpjpe_mm, e_offline.mpjpe_mm, 0.25);
  EXPECT_NEAR(online.summary.rms_px, offline.solution.summary.rms_px, 0.002);
}

TEST(LiveSolver, AWorkerThatFallsBehindSkipsTheOldestFramesAndCountsThem) {
  const Walk3Frames r = ReadWalk3(0.5);
  LiveSolveOptions options;
  options.queue_depth = 1;  // pushes far faster than 720p detection: most frames find the queue full
  LiveSolver live(TruthRig(), TruthSubject(), r.cameras, options);
  PushAll(&live, r);
  const solve::MotionSolution s = live.Finish();
  const LiveStats st = live.stats();
  std::printf("%d pushed, %d skipped, %d detected, %d late, %d instants\n", st.pushed, st.skipped, st.detected, st.late,
              st.instants);
  EXPECT_EQ(st.pushed, FrameCount(r));
  EXPECT_GT(st.skipped, 0);
  EXPECT_EQ(st.pushed, st.skipped + st.detected);  // every frame either detected or counted
  EXPECT_GE(st.instants, 1);
  EXPECT_EQ(static_cast<int>(s.frames.size()), st.instants);
  EXPECT_EQ(s.motion.num_frames(), st.instants);
  EXPECT_EQ(s.summary.frames, st.instants);
  EXPECT_THROW(live.Push(0, r.frames[0][0]), std::logic_error);
  EXPECT_THROW(live.Finish(), std::logic_error);
}

}  // namespace
}  // namespace hanimcap::pipeline
