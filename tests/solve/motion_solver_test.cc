#include "solve/motion_solver.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <gtest/gtest.h>

#include "solve/motion_smoothing.h"
#include "tests/option_check_util.h"
#include "tests/solve/projected_frame.h"

namespace hanimcap {
namespace {

using solve_test::Scene;

constexpr double kFps = 30;
constexpr double kSigmaPx = 0.3;  // a good detection's corner noise

// `count` frames of a built-in motion from `first`, each projected with its own noise draw.
struct Sequence {
  std::vector<hanim::Pose> truth;
  std::vector<solve::InstantObservations> frames;
};

Sequence MakeSequence(const Scene& scene, const std::string& motion, int first, int count, double sigma_px) {
  const hanim::Motion m = hanim::BuiltinMotion(motion, scene.body.skeleton(), (first + count) / kFps + 1, kFps);
  Sequence s;
  for (int i = 0; i < count; ++i) {
    s.truth.push_back(m.frames.at(first + i));
    solve::InstantObservations f = solve_test::Project(scene, s.truth.back(), sigma_px, 100 + i);
    f.instant = i;
    f.t_ns = 5'000'000'000 + m.t_ns.at(first + i);  // a clock that does not start at 0
    s.frames.push_back(std::move(f));
  }
  return s;
}

// Mean distance of the joint centres from the truth's.
double MeanJointErrorMm(const Scene& scene, const hanim::Pose& truth, const hanim::Pose& estimate) {
  std::vector<hanim::Rigid> wt, we;
  hanim::SegmentTransforms(scene.body, truth, &wt);
  hanim::SegmentTransforms(scene.body, estimate, &we);
  const auto pt = hanim::JointPositions(scene.body, wt);
  const auto pe = hanim::JointPositions(scene.body, we);
  double sum = 0;
  for (size_t j = 0; j < pt.size(); ++j) sum += (pt[j] - pe[j]).norm();
  return 1e3 * sum / static_cast<double>(pt.size());
}

solve::PoseSolver MakeSolver(const Scene& scene) { return solve::PoseSolver(scene.body, scene.tags, scene.rig); }

TEST(SolveMotion, SolvesAWalkFrameByFrameFromAnInitialisedFirstFrame) {
  const Scene scene;
  const Sequence seq = MakeSequence(scene, "walk", 0, 12, kSigmaPx);
  const solve::MotionSolution s = solve::SolveMotion(MakeSolver(scene), seq.frames, kFps);
  ASSERT_EQ(s.motion.num_frames(), 12);
  EXPECT_EQ(s.motion.loa, 1);
  EXPECT_EQ(s.motion.t_ns.front(), 0);  // from the first frame, as the truth's
  EXPECT_EQ(s.motion.t_ns[3], seq.frames[3].t_ns - seq.frames[0].t_ns);
  EXPECT_EQ(s.frames[0].status, solve::FrameStatus::kInitialised);
  EXPECT_EQ(s.summary.initialised, 1);
  EXPECT_EQ(s.summary.solved, 11);
  EXPECT_EQ(s.summary.bridged, 0);
  double worst = 0;
  for (int i = 0; i < 12; ++i) {
    worst = std::max(worst, MeanJointErrorMm(scene, seq.truth[i], s.motion.frames[i]));
    EXPECT_GT(s.frames[i].confidence, 0.9);
  }
  // The single-frame solver's accuracy at this noise (pose_solver_test: 0.7-1.0 mm); measured worst
  // 0.63 mm over these frames.
  std::printf("worst mean joint error %.2f mm; %.2f ms per frame; rms %.3f px\n", worst, s.summary.ms_per_frame,
              s.summary.rms_px);
  EXPECT_LT(worst, 1.5);
  // The RMS corner error (a 2-D distance) of exact projections plus N(0, 0.3 px) per coordinate is
  // sqrt(2) 0.3 = 0.424 px, less what the pose's freedoms absorb; measured 0.404 px.
  EXPECT_NEAR(s.summary.rms_px, std::sqrt(2.0) * kSigmaPx, 0.03);
  EXPECT_LT(s.summary.rms_px, std::sqrt(2.0) * kSigmaPx);
}

TEST(SolveMotion, BridgesFramesWithTooFewTagsWithFallingConfidence) {
  const Scene scene;
  Sequence seq = MakeSequence(scene, "walk", 0, 12, kSigmaPx);
  for (int i = 4; i <= 7; ++i) seq.frames[i].sightings.resize(i == 5 ? 2 : 0);  // 2 < min_sightings
  const solve::MotionSolution s = solve::SolveMotion(MakeSolver(scene), seq.frames, kFps);
  EXPECT_EQ(s.summary.bridged, 4);
  for (int i = 4; i <= 7; ++i) {
    EXPECT_EQ(s.frames[i].status, solve::FrameStatus::kBridged) << i;
    EXPECT_EQ(s.frames[i].stats.sightings, 0) << i;
    for (const auto& q : s.motion.frames[i].rotations) ASSERT_TRUE(q.coeffs().allFinite());
  }
  // Half the confidence per 0.1 s from the nearest solved frame: 1/30 s and 2/30 s away (frame times
  // are whole nanoseconds, hence the tolerance).
  EXPECT_NEAR(s.frames[4].confidence, s.frames[3].confidence * std::exp2(-1.0 / 3), 1e-8);
  EXPECT_NEAR(s.frames[5].confidence, s.frames[3].confidence * std::exp2(-2.0 / 3), 1e-8);
  EXPECT_LT(s.frames[5].confidence, s.frames[4].confidence);
  // Halfway between frames 3 and 8 in time, the root lies halfway between theirs.
  const Eigen::Vector3d mid = 0.5 * (s.motion.frames[3].root_translation + s.motion.frames[8].root_translation);
  EXPECT_LT((0.4 * s.motion.frames[3].root_translation + 0.6 * s.motion.frames[8].root_translation -
             s.motion.frames[6].root_translation)
                .norm(),
            1e-9);
  EXPECT_GT((mid - s.motion.frames[3].root_translation).norm(), 0.01);  // the subject walked: a real interpolation
  // Bridging a walk linearly over 5 frames (0.17 s) misses the swinging limbs by centimetres, not
  // decimetres: measured 9-17 mm mean.
  for (int i = 4; i <= 7; ++i) EXPECT_LT(MeanJointErrorMm(scene, seq.truth[i], s.motion.frames[i]), 30) << i;
  // The solved frames after the gap are back on track.
  EXPECT_LT(MeanJointErrorMm(scene, seq.truth[9], s.motion.frames[9]), 1.5);
}

TEST(SolveMotion, FramesWithNoTagsAtAllAreHeldAtTheDefaultPoseWithZeroConfidence) {
  const Scene scene;
  std::vector<solve::InstantObservations> frames(3);
  for (int i = 0; i < 3; ++i) frames[i].t_ns = i * 33'333'333;
  const solve::MotionSolution s = solve::SolveMotion(MakeSolver(scene), frames, kFps);
  ASSERT_EQ(s.motion.num_frames(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.frames[i].status, solve::FrameStatus::kBridged);
    EXPECT_EQ(s.frames[i].confidence, 0);
    EXPECT_EQ(s.motion.frames[i].root_translation, Eigen::Vector3d::Zero());
  }
}

TEST(SolveMotion, ReinitialisesWhenThePredictionIsLost) {
  const Scene scene;
  // A walk, then without transition a squat: the prediction from the walk is far off.
  Sequence seq = MakeSequence(scene, "walk", 0, 4, kSigmaPx);
  const Sequence squat = MakeSequence(scene, "squat", 40, 3, kSigmaPx);
  for (int i = 0; i < 3; ++i) {
    seq.truth.push_back(squat.truth[i]);
    solve::InstantObservations f = squat.frames[i];
    f.instant = 4 + i;
    f.t_ns = seq.frames.back().t_ns + 33'333'333;
    seq.frames.push_back(f);
  }
  const solve::MotionSolution s = solve::SolveMotion(MakeSolver(scene), seq.frames, kFps);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LT(MeanJointErrorMm(scene, seq.truth[i], s.motion.frames[i]), 1.5) << i;
  }
}

TEST(SolveMotion, SmoothingLowersTheErrorOfNoisyFrames) {
  const Scene scene;
  // 3 px of corner noise, ten times a good detection's: each frame's solve scatters by millimetres.
  const Sequence seq = MakeSequence(scene, "squat", 0, 24, 3.0);
  solve::MotionSolveOptions options;
  const solve::MotionSolution raw = solve::SolveMotion(MakeSolver(scene), seq.frames, kFps, options);
  options.smoothing.enabled = true;
  options.smoothing.window = 12;
  const solve::MotionSolution smooth = solve::SolveMotion(MakeSolver(scene), seq.frames, kFps, options);
  double raw_mm = 0, smooth_mm = 0;
  for (int i = 0; i < 24; ++i) {
    raw_mm += MeanJointErrorMm(scene, seq.truth[i], raw.motion.frames[i]) / 24;
    smooth_mm += MeanJointErrorMm(scene, seq.truth[i], smooth.motion.frames[i]) / 24;
  }
  std::printf("mean joint error: per frame %.2f mm, smoothed %.2f mm (%.3f s)\n", raw_mm, smooth_mm,
              smooth.summary.smoothing_seconds);
  EXPECT_LT(smooth_mm, 0.8 * raw_mm);
}

TEST(SolveMotion, TheTriangulateThenFitBaselineRunsTheSameSequence) {
  const Scene scene;
  const Sequence seq = MakeSequence(scene, "walk", 0, 12, kSigmaPx);
  solve::MotionSolveOptions options;
  options.method = solve::SolveMethod::kTriangulateThenFit;
  const solve::MotionSolution s = solve::SolveMotion(MakeSolver(scene), seq.frames, kFps, options);
  ASSERT_EQ(s.motion.num_frames(), 12);
  EXPECT_EQ(s.frames[0].status, solve::FrameStatus::kInitialised);
  EXPECT_EQ(s.summary.solved, 11);
  double worst = 0;
  for (int i = 0; i < 12; ++i) {
    worst = std::max(worst, MeanJointErrorMm(scene, seq.truth[i], s.motion.frames[i]));
    EXPECT_GT(s.frames[i].stats.sightings, 15) << i;  // tags seen by two cameras or more: measured 17-27
    EXPECT_GT(s.frames[i].rms_mm, 0) << i;
  }
  // Measured worst 7.5 mm (the corner solver: 0.63 mm on the same frames): where a segment keeps one
  // triangulated tag, only the joint limits hold its twist about the line to that tag and where its
  // child's joint lies, which is what the baseline costs (triangulate_test: 0.6-2.1 mm on frames
  // that see more).
  std::printf("baseline: worst mean joint error %.2f mm\n", worst);
  EXPECT_LT(worst, 20);
  EXPECT_GT(worst, 2 * 0.63);
  options.smoothing.enabled = true;
  EXPECT_THROW(solve::SolveMotion(MakeSolver(scene), seq.frames, kFps, options), std::invalid_argument);
}

TEST(SolveMotion, FramesOutOfTimeOrderAreRefused) {
  const Scene scene;
  std::vector<solve::InstantObservations> frames(2);
  frames[0].t_ns = 10;
  frames[1].t_ns = 10;
  EXPECT_THROW(solve::SolveMotion(MakeSolver(scene), frames, kFps), std::invalid_argument);
}

TEST(SmoothingOptions, CheckNamesTheFieldOfABadValue) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(solve::SmoothingOptions{}), "");
  EXPECT_EQ(CheckMessageWith<solve::SmoothingOptions>([](auto& o) { o.rotation_accel_sigma_rad = 0; }),
            "SmoothingOptions::rotation_accel_sigma_rad = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::SmoothingOptions>([](auto& o) { o.translation_accel_sigma_m = -1; }),
            "SmoothingOptions::translation_accel_sigma_m = -1: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::SmoothingOptions>([](auto& o) { o.window = 2; }),
            "SmoothingOptions::window = 2: must be at least 3 frames");
}

TEST(MotionSolveOptions, CheckNamesTheFieldOfABadValueAndChecksTheNestedOptions) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(solve::MotionSolveOptions{}), "");
  EXPECT_EQ(CheckMessageWith<solve::MotionSolveOptions>([](auto& o) { o.lost_rms_px = 0; }),
            "MotionSolveOptions::lost_rms_px = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::MotionSolveOptions>([](auto& o) { o.lost_rms_mm = 0; }),
            "MotionSolveOptions::lost_rms_mm = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::MotionSolveOptions>([](auto& o) { o.solver.huber_sigmas = 0; }),
            "PoseSolverOptions::huber_sigmas = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::MotionSolveOptions>([](auto& o) { o.init.max_center_m = 0; }),
            "InitOptions::max_center_m = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::MotionSolveOptions>([](auto& o) { o.triangulation.max_rms_px = 0; }),
            "TriangulationOptions::max_rms_px = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::MotionSolveOptions>([](auto& o) { o.fit.point_sigma_m = 0; }),
            "FitOptions::point_sigma_m = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<solve::MotionSolveOptions>([](auto& o) { o.smoothing.window = 0; }),
            "SmoothingOptions::window = 0: must be at least 3 frames");
}

TEST(SolveMotion, RefusesOptionsThatFailTheirCheck) {
  const Scene scene;
  solve::MotionSolveOptions options;
  options.smoothing.window = 1;
  EXPECT_THROW(solve::SolveMotion(MakeSolver(scene), {}, kFps, options), std::invalid_argument);
  std::vector<hanim::Pose> poses;
  EXPECT_THROW(solve::SmoothMotion(MakeSolver(scene), {}, options.smoothing, &poses), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap
