// The live solve on the bundled recording walk3 (3 x 1280x720 MJPEG, 30 fps, a rendered walk with
// its truth), its frames pushed as capture threads would push them.
#include "tools/live_solve.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "calib/rig.h"
#include "capture/gray_decoder.h"
#include "capture/session_reader.h"
#include "hanim/motion_json.h"
#include "hanim/subject.h"
#include "solve/metrics.h"
#include "tools/session_solve.h"

namespace hanimcap::hanimcap {
namespace {

const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

// The session's cameras and, per camera, its frames (undecoded: the live solver decodes) of the
// first `seconds`.
struct Recording {
  std::vector<capture::CameraInfo> cameras;
  std::vector<std::vector<capture::Frame>> frames;
};

Recording Read(double seconds) {
  capture::SessionReaderOptions options;
  options.decode = false;
  capture::SessionReader reader(kWalk3, options);
  Recording r;
  r.cameras = reader.cameras();
  r.frames.resize(r.cameras.size());
  for (size_t c = 0; c < r.cameras.size(); ++c) {
    for (size_t k = 0; k < reader.num_frames(static_cast<int>(c)); ++k) {
      capture::Frame f = reader.ReadFrame(static_cast<int>(c), k, false);
      if (!r.frames[c].empty() && f.t_ns - r.frames[c].front().t_ns > static_cast<int64_t>(seconds * 1e9)) break;
      r.frames[c].push_back(std::move(f));
    }
  }
  return r;
}

hanim::Subject TruthSubject() {
  hanim::Subject s = hanim::ReadSubject(kWalk3 + "/truth/subject.yaml");
  s.loa = 1;
  return s;
}

calib::Rig TruthRig() { return calib::ReadRig(kWalk3 + "/truth/rig.yaml"); }

// One thread per camera, each pushing its frames in recorded order: as fast as it can, or `paced` as
// the cameras delivered them (by their host timestamps).
void PushAll(LiveSolver* live, const Recording& r, bool paced = false) {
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

int FrameCount(const Recording& r) {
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
  const Recording r = Read(kSeconds);
  const hanim::Subject subject = TruthSubject();

  LiveSolveOptions options;
  options.queue_depth = 64;  // holds every frame: nothing skipped, so the figures compare
  const auto t0 = std::chrono::steady_clock::now();
  LiveSolver live(TruthRig(), subject, r.cameras, options);
  PushAll(&live, r, true);
  const solve::MotionSolution online = live.Finish();
  const double live_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const LiveStats st = live.stats();

  // The offline solve of the same frames: the session's detections cut at the same time.
  SessionDetections detections = DetectSessionTags(kWalk3, MarkerFamily(subject.markers, "walk3"), 1, true);
  std::vector<capture::FrameDetections> kept;
  for (const capture::FrameDetections& d : detections.detections)
    if (d.t_ns <= r.frames[d.camera].back().t_ns) kept.push_back(d);
  detections.detections = kept;
  SessionSolveOptions offline_options;
  offline_options.rig_file = kWalk3 + "/truth/rig.yaml";
  offline_options.subject_file = kWalk3 + "/truth/subject.yaml";
  offline_options.quiet = true;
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
  // The online grouping forms the offline instants, with the same sightings.
  ASSERT_EQ(online.frames.size(), offline.frames.size());
  EXPECT_EQ(st.instants, static_cast<int>(offline.frames.size()));
  EXPECT_EQ(online.summary.frames, st.instants);
  for (size_t i = 0; i < offline.frames.size(); ++i) {
    EXPECT_EQ(online.frames[i].stats.sightings, offline.solution.frames[i].stats.sightings) << i;
    EXPECT_EQ(online.frames[i].status, offline.solution.frames[i].status) << i;
  }
  EXPECT_EQ(e_live.frames, e_offline.frames);
  // Same instants and sightings, the same causal pass (no instant is bridged, so SolveMotion's
  // interpolation changes nothing); what differs is each instant's time: the host clock through the
  // running median of the clock shift, against the reference camera's device clock shifted by the
  // whole session's median. The times move the constant-velocity prediction, which is the solve's
  // start and its weak prior's centre. Measured: MPJPE live 13.889 mm, offline 13.979 mm (0.09 mm,
  // 0.7 %); RMS 0.1254 px both.
  EXPECT_NEAR(e_live.mpjpe_mm, e_offline.mpjpe_mm, 0.25);
  EXPECT_NEAR(online.summary.rms_px, offline.solution.summary.rms_px, 0.002);
}

TEST(LiveSolver, AWorkerThatFallsBehindSkipsTheOldestFramesAndCountsThem) {
  const Recording r = Read(0.5);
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

TEST(LiveSolver, PreviewDrawsTagsAndSkeletonOnEachCamerasImage) {
  const Recording r = Read(0.2);
  LiveSolver live(TruthRig(), TruthSubject(), r.cameras);
  std::vector<cv::Mat> before = live.Preview();
  ASSERT_EQ(before.size(), 3u);
  for (const cv::Mat& m : before) EXPECT_EQ(m.size(), cv::Size(1280, 720));
  EXPECT_THROW(live.Push(3, r.frames[0][0]), std::out_of_range);
  constexpr size_t kFrame = 5;
  for (int c = 0; c < 3; ++c) live.Push(c, r.frames[c][kFrame]);
  const solve::MotionSolution s = live.Finish();
  ASSERT_EQ(s.frames.size(), 1u);
  EXPECT_EQ(s.frames[0].status, solve::FrameStatus::kInitialised);
  const std::vector<cv::Mat> preview = live.Preview();
  ASSERT_EQ(preview.size(), 3u);
  capture::GrayDecoder decoder;
  for (int c = 0; c < 3; ++c) {
    const cv::Mat& image = preview[c];
    ASSERT_EQ(image.size(), cv::Size(1280, 720));
    ASSERT_EQ(image.type(), CV_8UC3);
    cv::Mat gray, plain, diff;
    std::string error;
    const capture::Frame& f = r.frames[c][kFrame];
    ASSERT_TRUE(decoder.Decode(f.data.data(), f.data.size(), r.cameras[c].format, 1280, 720, &gray, &error)) << error;
    cv::cvtColor(gray, plain, cv::COLOR_GRAY2BGR);
    cv::absdiff(image, plain, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    // The overlay colours over the gray image (where R = G = B), anti-aliased edges included: the
    // solved tags magenta, the skeleton yellow. The detected tags' green lies under the magenta of
    // the solved tags, 0.13 px away: none is left to count (measured 0 px).
    std::vector<cv::Mat> bgr;
    cv::split(image, bgr);
    cv::Mat b, g, rr;
    bgr[0].convertTo(b, CV_32S);
    bgr[1].convertTo(g, CV_32S);
    bgr[2].convertTo(rr, CV_32S);
    auto count = [](const cv::Mat& excess) { return cv::countNonZero(excess > 60); };
    const cv::Mat magenta_excess = cv::min(b, rr) - g, yellow_excess = cv::min(g, rr) - b;
    const int changed = cv::countNonZero(diff), magenta = count(magenta_excess), yellow = count(yellow_excess);
    // Measured 19000-21000 changed, 2950-3070 magenta, 5000-5900 yellow.
    std::printf("cam%d: %d pixels changed; %d magenta, %d yellow\n", c, changed, magenta, yellow);
    EXPECT_GT(changed, 10000) << c;
    EXPECT_GT(magenta, 1000) << c;
    EXPECT_GT(yellow, 2000) << c;
  }
}

}  // namespace
}  // namespace hanimcap::hanimcap
