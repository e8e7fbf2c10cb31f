// The pose solver on synthetic observations: every tag corner that faces a camera and lands in its
// image, projected from a true pose of a built-in motion with Gaussian pixel noise of known sigma
// (no rendering, no occlusion), solved from a perturbed start.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calib/example_rigs.h"
#include "hanim/builtin_motions.h"
#include "hanim/rotation.h"
#include "hanim/subject.h"
#include "solve/joint_limits.h"
#include "solve/pose_solver.h"
#include "synth/random.h"
#include "synth/subject_variation.h"
#include "tests/option_check_util.h"
#include "tests/solve/projected_frame.h"
#include "util/cpu_time.h"

namespace hanimcap::solve {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Scene {
  hanim::Body body;
  std::vector<hanim::PlacedTag> tags;
  calib::Rig rig;
};

Scene MakeScene(const std::string& rig_name) {
  const hanim::Subject subject = synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected);
  hanim::Body body = hanim::MakeBody(subject);
  std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, subject.markers);
  return {std::move(body), std::move(tags), calib::ExampleRig(rig_name)};
}

hanim::Pose MotionFrame(const Scene& scene, const std::string& motion, int frame) {
  return hanim::BuiltinMotion(motion, scene.body.skeleton(), 3, 30).frames.at(frame);
}

// Every tag that faces a camera (at under 90 degrees) with all four corners in its image, with
// N(0, sigma) on each pixel coordinate; keep(tag) drops tags (occlusion).
InstantObservations Observe(const Scene& scene, const hanim::Pose& pose, double sigma_px, uint64_t seed,
                            std::function<bool(int)> keep = {}) {
  return solve_test::Project(scene.body, scene.tags, scene.rig, pose, sigma_px, seed, {90, 0, std::move(keep)});
}

// Each joint turned 10-20 deg about a random axis, the root moved by 5 cm.
hanim::Pose Perturb(const hanim::Pose& truth, uint64_t seed) {
  synth::Rng rng = synth::MakeRng(seed, synth::Stream::kMounts);
  hanim::Pose p = truth;
  for (Eigen::Quaterniond& q : p.rotations) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(synth::Normal(rng, 0, 1), synth::Normal(rng, 0, 1), synth::Normal(rng, 0, 1)).normalized();
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(synth::Uniform(rng, 10, 20) * kDeg, axis));
  }
  const Eigen::Vector3d d(synth::Normal(rng, 0, 1), synth::Normal(rng, 0, 1), synth::Normal(rng, 0, 1));
  p.root_translation += 0.05 * d.normalized();
  return p;
}

struct Errors {
  double max_joint_mm = 0;
  double rms_joint_mm = 0;
  double max_angle_deg = 0;
  double rms_angle_deg = 0;
  std::string worst_angle_joint;
};

// The joints whose rotation the sightings determine: a joint's rotation is its segment's
// orientation relative to its parent's, so both segments must carry a tag seen (the root: its own
// orientation, fixed by the pelvis and torso through the solver's gauge term). A joint with tags only
// below it (an elbow whose forearm tag is hidden, its hand's seen) trades its twist with its child's.
std::vector<bool> DeterminedJoints(const Scene& scene, const InstantObservations& frame) {
  const hanim::Skeleton& skeleton = scene.body.skeleton();
  std::vector<bool> tagged(skeleton.num_joints(), false);
  for (const TagSighting& s : frame.sightings) tagged[scene.tags[s.tag].joint] = true;
  std::vector<bool> determined(skeleton.num_joints(), true);
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    const int parent = skeleton.joints()[j].parent;
    determined[j] = tagged[j] && (parent == 0 || tagged[parent]);
  }
  return determined;
}

// Joint centre errors over all joints, rotation errors over `determined` ones (all when empty).
Errors Compare(const hanim::Body& body, const hanim::Pose& solved, const hanim::Pose& truth,
               const std::vector<bool>& determined = {}) {
  std::vector<hanim::Rigid> ws, wt;
  hanim::SegmentTransforms(body, solved, &ws);
  hanim::SegmentTransforms(body, truth, &wt);
  const auto ps = hanim::JointPositions(body, ws), pt = hanim::JointPositions(body, wt);
  Errors e;
  for (int j = 0; j < body.num_joints(); ++j) {
    const double d = (ps[j] - pt[j]).norm() * 1e3;
    e.max_joint_mm = std::max(e.max_joint_mm, d);
    e.rms_joint_mm += d * d;
    if (!determined.empty() && !determined[j]) continue;
    const double a = hanim::AngleBetween(solved.rotations[j], truth.rotations[j]) / kDeg;
    if (a > e.max_angle_deg) {
      e.max_angle_deg = a;
      e.worst_angle_joint = body.skeleton().joints()[j].name;
    }
    e.rms_angle_deg += a * a;
  }
  e.rms_joint_mm = std::sqrt(e.rms_joint_mm / body.num_joints());
  const auto n_angles = determined.empty() ? body.num_joints() : std::count(determined.begin(), determined.end(), true);
  e.rms_angle_deg = std::sqrt(e.rms_angle_deg / n_angles);
  return e;
}

void Print(const char* what, const PoseSolveStats& s, const Errors& e) {
  std::printf(
      "%s: %d sightings in %d cameras, %d iterations, %.2f ms, rms %.3f px, %d outliers; joints max %.3f mm "
      "rms %.3f mm; angles max %.3f deg (%s) rms %.3f deg\n",
      what, s.sightings, s.cameras, s.iterations, s.seconds * 1e3, s.rms_px, s.outliers, e.max_joint_mm, e.rms_joint_mm,
      e.max_angle_deg, e.worst_angle_joint.c_str(), e.rms_angle_deg);
}

constexpr double kSigmaPx = 0.3;  // about what the detector's refined corners of 20-40 px tags reach

// Solves `frame` from a perturbed start without a prior; prints and returns the errors.
Errors SolvePerturbed(const Scene& scene, const InstantObservations& frame, const hanim::Pose& truth, const char* what,
                      PoseSolveStats* stats, const PoseSolverOptions& options = {}) {
  const PoseSolver solver(scene.body, scene.tags, scene.rig, options);
  hanim::Pose solved;
  *stats = solver.Solve(frame, Perturb(truth, 2), nullptr, &solved);
  const Errors e = Compare(scene.body, solved, truth, DeterminedJoints(scene, frame));
  Print(what, *stats, e);
  return e;
}

// Gaussian noise alone puts a whitened 2-D corner error beyond 3 sigma with probability
// exp(-9/2) = 1.1 %: that many "outliers" are inliers.
int NoiseOutliers(int corners) { return static_cast<int>(std::ceil(3 * 0.011 * corners)); }

TEST(PoseSolver, RecoversWalkPoseFromPerturbedStartWithFourCameras) {
  const Scene scene = MakeScene("studio4");
  const hanim::Pose truth = MotionFrame(scene, "walk", 20);
  const InstantObservations frame = Observe(scene, truth, kSigmaPx, 1);
  PoseSolveStats stats;
  const Errors e = SolvePerturbed(scene, frame, truth, "walk, 4 cameras", &stats);
  EXPECT_TRUE(stats.converged);
  EXPECT_EQ(stats.cameras, 4);
  EXPECT_EQ(stats.corners, 4 * static_cast<int>(frame.sightings.size()));
  // What is left is the noise: rms of the 2-D error sqrt(2) sigma = 0.42 px, a little less for the
  // 57 fitted parameters among ~860 coordinates (measured 0.403).
  EXPECT_NEAR(stats.rms_px, std::sqrt(2.0) * kSigmaPx, 0.04);
  EXPECT_LE(stats.outliers, NoiseOutliers(stats.corners));
  // Tolerances 2x the worst over 8 noise and start seeds (joint centres 1.02 mm; angles rms 1.06,
  // max 3.57 deg, nearly always a wrist or a midtarsal: two 4 cm tags on the hand or the toes).
  EXPECT_LT(e.max_joint_mm, 2.0);
  EXPECT_LT(e.rms_angle_deg, 2.0);
  EXPECT_LT(e.max_angle_deg, 7.0);
}

TEST(PoseSolver, WrongIdTagIsAbsorbedByTheRobustLoss) {
  const Scene scene = MakeScene("studio4");
  const hanim::Pose truth = MotionFrame(scene, "walk", 20);
  InstantObservations frame = Observe(scene, truth, kSigmaPx, 1);
  // In camera 0, the sighting of the first tag seen there gets the corners of a tag on another
  // segment (a detector misreading the id): four corners tens of pixels from where they belong.
  TagSighting* wrong = nullptr;
  const TagSighting* other = nullptr;
  for (TagSighting& s : frame.sightings) {
    if (s.rig_camera != 0) continue;
    if (!wrong) {
      wrong = &s;
    } else if (scene.tags[s.tag].joint != scene.tags[wrong->tag].joint &&
               (s.corners[0] - wrong->corners[0]).norm() > 50) {
      other = &s;
    }
  }
  ASSERT_TRUE(wrong && other);
  wrong->corners = other->corners;
  PoseSolveStats stats;
  const Errors e = SolvePerturbed(scene, frame, truth, "walk, 4 cameras, one wrong id", &stats);
  EXPECT_TRUE(stats.converged);
  EXPECT_GE(stats.outliers, 4);
  EXPECT_LE(stats.outliers, 4 + NoiseOutliers(stats.corners));
  // The same tolerances as without the wrong tag: over 8 seeds the pose stays within 0.07 mm and
  // 0.13 deg of the same frame's without it.
  EXPECT_LT(e.max_joint_mm, 2.0);
  EXPECT_LT(e.rms_angle_deg, 2.0);
  EXPECT_LT(e.max_angle_deg, 7.0);
}

TEST(PoseSolver, RecoversPoseWithHalfTheTagsOccluded) {
  const Scene scene = MakeScene("studio4");
  const hanim::Pose truth = MotionFrame(scene, "squat", 30);
  const InstantObservations frame = Observe(scene, truth, kSigmaPx, 3, [](int tag) { return tag % 2 == 0; });
  PoseSolveStats stats;
  const Errors e = SolvePerturbed(scene, frame, truth, "squat, 4 cameras, half the tags", &stats);
  EXPECT_TRUE(stats.converged);
  EXPECT_LE(stats.outliers, NoiseOutliers(stats.corners));
  // Angles over the joints whose segment and parent segment both keep a seen tag. Tolerances 2x the
  // worst of 7 seeds in 8 (joints 3.7 mm, angles 2.0 deg); the 8th stops in a local minimum from
  // this 10-20 deg start, which is initialisation's job (solve/pose_init.h).
  EXPECT_LT(e.max_joint_mm, 7.5);
  EXPECT_LT(e.max_angle_deg, 4.0);
}

TEST(PoseSolver, MonocularRecoversTheJointsItSees) {
  Scene scene = MakeScene("studio4");
  scene.rig.cameras.resize(1);
  const hanim::Pose truth = MotionFrame(scene, "walk", 20);
  const InstantObservations frame = Observe(scene, truth, kSigmaPx, 4);
  const PoseSolver solver(scene.body, scene.tags, scene.rig);
  const hanim::Pose start = Perturb(truth, 2);
  hanim::Pose solved;
  const PoseSolveStats stats = solver.Solve(frame, start, nullptr, &solved);
  EXPECT_TRUE(stats.converged);
  EXPECT_EQ(stats.cameras, 1);
  // Joints with no seen tag on or below their segment keep the start; the others are fitted, and
  // every joint centre hangs from fitted joints only.
  std::vector<bool> fitted(scene.body.num_joints(), false);
  for (const TagSighting& s : frame.sightings) {
    for (int j = scene.tags[s.tag].joint; j >= 0; j = scene.body.skeleton().joints()[j].parent) fitted[j] = true;
  }
  for (int j = 0; j < scene.body.num_joints(); ++j) {
    if (!fitted[j]) {
      EXPECT_LT(hanim::AngleBetween(solved.rotations[j], start.rotations[j]), 1e-12) << j;
    }
  }
  const Errors e = Compare(scene.body, solved, truth, DeterminedJoints(scene, frame));
  Print("walk, 1 camera", stats, e);
  // A joint centre hangs from its ancestors' rotations: it was fitted when its parent was.
  std::vector<hanim::Rigid> ws, wt;
  hanim::SegmentTransforms(scene.body, solved, &ws);
  hanim::SegmentTransforms(scene.body, truth, &wt);
  const auto ps = hanim::JointPositions(scene.body, ws), pt = hanim::JointPositions(scene.body, wt);
  double max_mm = 0;
  for (int j = 0; j < scene.body.num_joints(); ++j) {
    const int parent = scene.body.skeleton().joints()[j].parent;
    if (parent < 0 || fitted[parent]) max_mm = std::max(max_mm, (ps[j] - pt[j]).norm() * 1e3);
  }
  std::printf("walk, 1 camera: %ld of %d joints fitted; fitted joint centres max %.2f mm\n",
              std::count(fitted.begin(), fitted.end(), true), scene.body.num_joints(), max_mm);
  // One camera sees depth only through the tags' size and perspective. Tolerances 2x the worst of 7
  // seeds in 8 (fitted joint centres 10.5 mm, angles 2.9 deg); the 8th strays far from this start.
  EXPECT_GE(std::count(fitted.begin(), fitted.end(), true), 14);
  EXPECT_LT(max_mm, 21.0);
  EXPECT_LT(e.max_angle_deg, 6.0);
  EXPECT_LT(e.max_angle_deg, 100.0);
}

// The right thigh's and shank's tags hidden: only the foot's say where the leg is, and with the leg
// nearly straight they barely say which way the knee bends.
TEST(PoseSolver, JointLimitPullsABackwardKneeForward) {
  const Scene scene = MakeScene("studio4");
  const hanim::Skeleton& skeleton = scene.body.skeleton();
  const int hip = skeleton.JointIndex("r_hip"), knee = skeleton.JointIndex("r_knee");
  const hanim::Pose truth = hanim::Pose::Identity(scene.body.num_joints());
  const InstantObservations frame = Observe(scene, truth, kSigmaPx, 5, [&](int tag) {
    return scene.tags[tag].joint != hip && scene.tags[tag].joint != knee;
  });
  hanim::Pose start = truth;
  start.rotations[knee] = Eigen::AngleAxisd(-25 * kDeg, Eigen::Vector3d::UnitX());  // the shank swung forward
  const JointLimit* limit = nullptr;
  const std::vector<JointLimit> limits = DefaultJointLimits(skeleton);
  for (const JointLimit& l : limits) {
    if (l.joint == knee) limit = &l;
  }
  ASSERT_NE(limit, nullptr);

  const auto knee_flexion = [&](const PoseSolverOptions& options) {
    hanim::Pose solved;
    const PoseSolveStats stats =
        PoseSolver(scene.body, scene.tags, scene.rig, options).Solve(frame, start, nullptr, &solved);
    EXPECT_TRUE(stats.converged);
    return EulerXZY(solved.rotations[knee])[0] / kDeg;
  };
  PoseSolverOptions no_limits;
  no_limits.joint_limit_sigma_rad = 1e6;
  const double free_flexion = knee_flexion(no_limits), limited_flexion = knee_flexion({});
  std::printf("knee flexion from -25 deg: %.2f deg without limits, %.2f deg with\n", free_flexion, limited_flexion);
  // At rest the knee's centre lies 7 cm in front of the hip-ankle line, so the foot's tags fit as
  // well with the knee mirrored behind it: without limits the solver stops at about -35 deg; with
  // them inside the range, near 0 or at the mirror image (about 15 deg), both anatomical.
  EXPECT_LT(free_flexion, limit->lo[0] / kDeg - 20);
  EXPECT_GE(limited_flexion, limit->lo[0] / kDeg - 0.5);
}

TEST(PoseSolver, JointLimitsDoNotMoveAPoseInsideThem) {
  const Scene scene = MakeScene("studio4");
  const hanim::Pose truth = MotionFrame(scene, "squat", 30);
  const InstantObservations frame = Observe(scene, truth, kSigmaPx, 6);
  PoseSolverOptions no_limits;
  no_limits.joint_limit_sigma_rad = 1e6;
  hanim::Pose with, without;
  PoseSolver(scene.body, scene.tags, scene.rig).Solve(frame, truth, nullptr, &with);
  PoseSolver(scene.body, scene.tags, scene.rig, no_limits).Solve(frame, truth, nullptr, &without);
  for (int j = 0; j < scene.body.num_joints(); ++j) {
    EXPECT_LT(hanim::AngleBetween(with.rotations[j], without.rotations[j]), 1e-9) << j;
  }
  EXPECT_LT((with.root_translation - without.root_translation).norm(), 1e-9);
}

// A walk solved frame after frame, each from the previous solution with it as the prior: the
// time per frame the solver's budget (2 ms, 4 cameras, one core) is about.
TEST(PoseSolver, TimePerFrameWarmStarted) {
  const Scene scene = MakeScene("studio4");
  const hanim::Motion walk = hanim::BuiltinMotion("walk", scene.body.skeleton(), 1, 30);
  const PoseSolver solver(scene.body, scene.tags, scene.rig);
  hanim::Pose pose = walk.frames[0];
  std::vector<double> ms, cpu_ms;  // wall time is what Solve reports; CPU time is immune to a busy machine
  double worst_mm = 0;
  int iterations = 0, sightings = 0;
  for (int f = 1; f < walk.num_frames(); ++f) {
    const InstantObservations frame = Observe(scene, walk.frames[f], kSigmaPx, 100 + f);
    const hanim::Pose previous = pose;
    const double cpu0 = util::ThreadCpuSeconds();
    const PoseSolveStats stats = solver.Solve(frame, previous, &previous, &pose);
    cpu_ms.push_back((util::ThreadCpuSeconds() - cpu0) * 1e3);
    EXPECT_TRUE(stats.converged) << f;
    ms.push_back(stats.seconds * 1e3);
    iterations += stats.iterations;
    sightings += stats.sightings;
    worst_mm = std::max(worst_mm, Compare(scene.body, pose, walk.frames[f]).max_joint_mm);
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  std::printf(
      "walk, 4 cameras, %zu frames warm-started: %.1f sightings and %.1f iterations per frame; ms per frame: "
      "wall min %.2f median %.2f, CPU min %.2f median %.2f max %.2f; worst joint %.2f mm\n",
      ms.size(), double(sightings) / ms.size(), double(iterations) / ms.size(), ms.front(), ms[ms.size() / 2],
      cpu_ms.front(), cpu_ms[cpu_ms.size() / 2], cpu_ms.back(), worst_mm);
  // The worst joint over 8 seeds: 2.1 mm. The time is printed, not bounded: it depends on the
  // machine's load.
  EXPECT_LT(worst_mm, 4.0);
}

TEST(PoseSolverOptions, CheckNamesTheFieldOfABadValue) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(PoseSolverOptions{}), "");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.min_corner_sigma_px = 0; }),
            "PoseSolverOptions::min_corner_sigma_px = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.huber_sigmas = -1; }),
            "PoseSolverOptions::huber_sigmas = -1: must be positive");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.prior_rotation_sigma_rad = 0; }),
            "PoseSolverOptions::prior_rotation_sigma_rad = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.prior_translation_sigma_m = 0; }),
            "PoseSolverOptions::prior_translation_sigma_m = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.extra_joint_sigma_rad = 0; }),
            "PoseSolverOptions::extra_joint_sigma_rad = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.joint_limit_sigma_rad = 0; }),
            "PoseSolverOptions::joint_limit_sigma_rad = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.max_iterations = -1; }),
            "PoseSolverOptions::max_iterations = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.function_tolerance = -1; }),
            "PoseSolverOptions::function_tolerance = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.gradient_tolerance = -1; }),
            "PoseSolverOptions::gradient_tolerance = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.parameter_tolerance = -1; }),
            "PoseSolverOptions::parameter_tolerance = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<PoseSolverOptions>([](auto& o) { o.num_threads = 0; }),
            "PoseSolverOptions::num_threads = 0: must be at least 1");
}

TEST(PoseSolver, RefusesOptionsThatFailTheirCheck) {
  const Scene scene = MakeScene("studio4");
  PoseSolverOptions options;
  options.huber_sigmas = 0;
  EXPECT_THROW(PoseSolver(scene.body, scene.tags, scene.rig, options), std::invalid_argument);
}

}  // namespace
}  // namespace hanimcap::solve
