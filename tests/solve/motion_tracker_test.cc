#include "solve/motion_tracker.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "tests/solve/projected_frame.h"

namespace hanimcap {
namespace {

using solve_test::Scene;

constexpr double kFps = 30;
constexpr double kSigmaPx = 0.3;  // a good detection's corner noise, as motion_solver_test's

// `count` frames of a walk, each projected with its own noise draw, on a clock that does not start at 0.
std::vector<solve::InstantObservations> Walk(const Scene& scene, int count) {
  const hanim::Motion m = hanim::BuiltinMotion("walk", scene.body.skeleton(), count / kFps + 1, kFps);
  std::vector<solve::InstantObservations> frames;
  for (int i = 0; i < count; ++i) {
    solve::InstantObservations f = solve_test::Project(scene, m.frames.at(i), kSigmaPx, 100 + i);
    f.instant = i;
    f.t_ns = 5'000'000'000 + m.t_ns.at(i);
    frames.push_back(std::move(f));
  }
  return frames;
}

void ExpectSamePose(const hanim::Pose& a, const hanim::Pose& b, int frame) {
  EXPECT_EQ(a.root_translation, b.root_translation) << frame;
  ASSERT_EQ(a.rotations.size(), b.rotations.size());
  for (size_t j = 0; j < a.rotations.size(); ++j) EXPECT_EQ(a.rotations[j].coeffs(), b.rotations[j].coeffs()) << frame;
}

// SolveMotion's forward pass is the tracker's, so stepping gives the very same numbers (not merely
// close ones) for every solved frame, with either method; a lost track (the walk turned into a
// squat without transition) is re-initialised the same way.
TEST(MotionTracker, SteppingGivesSolveMotionsSolvedFrames) {
  const Scene scene;
  const solve::PoseSolver solver(scene.body, scene.tags, scene.rig);
  std::vector<solve::InstantObservations> frames = Walk(scene, 10);
  const hanim::Motion squat = hanim::BuiltinMotion("squat", scene.body.skeleton(), 3, kFps);
  for (int i = 0; i < 2; ++i) {
    solve::InstantObservations f = solve_test::Project(scene, squat.frames.at(40 + i), kSigmaPx, 200 + i);
    f.instant = 10 + i;
    f.t_ns = frames.back().t_ns + 33'333'333;
    frames.push_back(std::move(f));
  }
  for (const solve::SolveMethod method : {solve::SolveMethod::kReprojection, solve::SolveMethod::kTriangulateThenFit}) {
    solve::MotionSolveOptions options;
    options.method = method;
    const solve::MotionSolution whole = solve::SolveMotion(solver, frames, kFps, options);
    solve::MotionTracker tracker(solver, options);
    int initialised = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
      hanim::Pose pose;
      const solve::SolvedFrame f = tracker.Step(frames[i], &pose);
      const solve::SolvedFrame& w = whole.frames[i];
      ASSERT_NE(f.status, solve::FrameStatus::kBridged) << i;
      EXPECT_EQ(f.status, w.status) << i;
      EXPECT_EQ(f.frame, w.frame);
      EXPECT_EQ(f.t_ns, w.t_ns);
      EXPECT_EQ(f.confidence, w.confidence) << i;
      EXPECT_EQ(f.stats.sightings, w.stats.sightings) << i;
      EXPECT_EQ(f.stats.rms_px, w.stats.rms_px) << i;
      EXPECT_EQ(f.rms_mm, w.rms_mm) << i;
      ExpectSamePose(pose, whole.motion.frames[i], static_cast<int>(i));
      initialised += f.status == solve::FrameStatus::kInitialised;
    }
    EXPECT_GE(initialised, 1);  // the first frame at least
    EXPECT_EQ(tracker.summary().frames, 12);
    EXPECT_EQ(tracker.summary().solved, whole.summary.solved);
    EXPECT_EQ(tracker.summary().initialised, whole.summary.initialised);
    EXPECT_EQ(tracker.summary().rms_px, whole.summary.rms_px);
  }
}

// Too few sightings: the last solved pose held, its confidence halved per 0.1 s; the frame after
// the gap is solved as SolveMotion solves it (which only differs in interpolating the gap).
TEST(MotionTracker, AGapHoldsTheLastPoseWithDecayingConfidence) {
  const Scene scene;
  const solve::PoseSolver solver(scene.body, scene.tags, scene.rig);
  std::vector<solve::InstantObservations> frames = Walk(scene, 10);
  for (int i = 4; i <= 7; ++i) frames[i].sightings.resize(i == 5 ? 2 : 0);  // 2 < min_sightings
  const solve::MotionSolution whole = solve::SolveMotion(solver, frames, kFps);
  solve::MotionTracker tracker(solver);
  std::vector<hanim::Pose> poses(frames.size());
  std::vector<solve::SolvedFrame> steps;
  for (size_t i = 0; i < frames.size(); ++i) steps.push_back(tracker.Step(frames[i], &poses[i]));
  for (int i = 4; i <= 7; ++i) {
    EXPECT_EQ(steps[i].status, solve::FrameStatus::kBridged) << i;
    EXPECT_EQ(steps[i].stats.sightings, 0) << i;
    ExpectSamePose(poses[i], poses[3], i);
    // (i - 3) frames of 1/30 s after frame 3; frame times are whole nanoseconds, hence the tolerance.
    EXPECT_NEAR(steps[i].confidence, steps[3].confidence * std::exp2(-(i - 3) / 3.0), 1e-8) << i;
  }
  EXPECT_LT(steps[7].confidence, steps[4].confidence);
  EXPECT_GT(steps[3].confidence, 0.9);
  for (int i : {0, 1, 2, 3, 8, 9}) {
    EXPECT_EQ(steps[i].status, whole.frames[i].status) << i;
    ExpectSamePose(poses[i], whole.motion.frames[i], i);
  }
  EXPECT_EQ(steps[8].status, solve::FrameStatus::kSolved);  // 5 frames (0.17 s) apart: still tracking
  EXPECT_EQ(tracker.summary().bridged, 4);
}

TEST(MotionTracker, BeforeAnySolvedFrameTheDefaultPoseWithZeroConfidence) {
  const Scene scene;
  const solve::PoseSolver solver(scene.body, scene.tags, scene.rig);
  solve::MotionTracker tracker(solver);
  solve::InstantObservations empty;
  empty.t_ns = 7;
  hanim::Pose pose;
  const solve::SolvedFrame f = tracker.Step(empty, &pose);
  EXPECT_EQ(f.status, solve::FrameStatus::kBridged);
  EXPECT_EQ(f.confidence, 0);
  EXPECT_EQ(f.t_ns, 0);
  ExpectSamePose(pose, hanim::Pose::Identity(scene.body.skeleton().num_joints()), 0);
  EXPECT_THROW(tracker.Step(empty, &pose), std::invalid_argument);  // not later than the last
}

TEST(MotionTracker, RefusesOptionsThatFailTheirCheck) {
  const Scene scene;
  const solve::PoseSolver solver(scene.body, scene.tags, scene.rig);
  solve::MotionSolveOptions options;
  options.lost_rms_px = 0;
  EXPECT_THROW(solve::MotionTracker(solver, options), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
