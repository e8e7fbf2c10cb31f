// Subject calibration on synthetic observations: a drawn subject (scales and mounts off the nominal)
// moving through built-in motions in the studio4 rig, every tag that faces a camera projected exactly
// plus Gaussian pixel noise (tests/solve/projected_frame.h), the start poses solved frame by frame
// with the nominal body as the pipeline does.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "calib/example_rigs.h"
#include "hanim/builtin_motions.h"
#include "hanim/subject.h"
#include "solve/pose_solver.h"
#include "solve/subject_calibration.h"
#include "synth/subject_variation.h"
#include "tests/option_check_util.h"
#include "tests/solve/projected_frame.h"

namespace hanimcap::solve {
namespace {

constexpr double kSigmaPx = 0.3;
constexpr double kDeg = std::numbers::pi / 180.0;

// Projected corners carry Gaussian noise and no bias at any size, so every tag is used (the default
// leaves out small tags, whose detected corners are biased enough to bias their depth).
SubjectCalibrationOptions AllTags() {
  SubjectCalibrationOptions o;
  o.min_tag_side_px = 0;
  return o;
}

struct Truth {
  hanim::Subject subject;
  hanim::Body body;
  std::vector<hanim::PlacedTag> tags;
};

Truth MakeTruth(const hanim::Subject& subject) {
  hanim::Body body = hanim::MakeBody(subject);
  std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, subject.markers);
  return {subject, std::move(body), std::move(tags)};
}

// Wider than a session's default draw: segments up to about 10 % off, tags about 1 cm and 10 deg.
synth::SubjectVariationOptions LargeVariation() {
  synth::SubjectVariationOptions o;
  o.height_sigma = 0.02;
  o.segment_sigma = 0.035;
  o.asymmetry_sigma = 0.01;
  o.mount_position_sigma = 0.006;
  o.mount_tilt_sigma = 0.08;
  o.mount_rotation_sigma = 0.1;
  o.mount_standoff_sigma = 0.001;
  return o;
}

hanim::Subject Nominal() { return synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected); }

// The poses the pipeline would start from: each frame solved alone with the nominal body, from the
// truth (the tests' frames are too far apart for a warm start from the previous one).
std::vector<hanim::Pose> NominalPoses(const calib::Rig& rig, const std::vector<InstantObservations>& frames,
                                      const std::vector<hanim::Pose>& truth) {
  const hanim::Subject nominal = Nominal();
  hanim::Body body = hanim::MakeBody(nominal);
  std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, nominal.markers);
  const PoseSolver solver(std::move(body), std::move(tags), rig);
  std::vector<hanim::Pose> poses(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) solver.Solve(frames[i], truth[i], nullptr, &poses[i]);
  return poses;
}

// `per_motion` frames of each motion, spread over it.
std::vector<hanim::Pose> MotionSamples(const hanim::Skeleton& skeleton, const std::vector<std::string>& motions,
                                       int per_motion) {
  std::vector<hanim::Pose> out;
  for (const std::string& name : motions) {
    const hanim::Motion m = hanim::BuiltinMotion(name, skeleton, 6, 30);
    for (int k = 0; k < per_motion; ++k) out.push_back(m.frames[(k * (m.num_frames() - 1)) / (per_motion - 1)]);
  }
  return out;
}

std::vector<InstantObservations> Observe(const Truth& truth, const calib::Rig& rig,
                                         const std::vector<hanim::Pose>& poses) {
  std::vector<InstantObservations> frames;
  for (size_t i = 0; i < poses.size(); ++i) {
    frames.push_back(solve_test::Project(truth.body, truth.tags, rig, poses[i], kSigmaPx, 100 + i));
    frames.back().instant = static_cast<int>(i);
    frames.back().t_ns = static_cast<int64_t>(i) * 33'333'333;
  }
  return frames;
}

// The rest positions of every joint centre relative to the root's.
std::vector<Eigen::Vector3d> RestCentres(const hanim::Body& body) {
  std::vector<Eigen::Vector3d> out;
  for (int j = 0; j < body.num_joints(); ++j) out.push_back(body.center(j) - body.center(0));
  return out;
}

TEST(SubjectCalibration, ModelMatchesBodyAndPlaceTags) {
  // With the truth as the nominal subject and the truth poses, the calibration's own kinematics must
  // reproduce the exact projections (its vertical-shift gauge and scaled tag placement included).
  const calib::Rig rig = calib::ExampleRig("studio4");
  const Truth truth =
      MakeTruth(synth::DrawSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected, 7, LargeVariation()));
  const std::vector<hanim::Pose> poses = MotionSamples(truth.body.skeleton(), {"squat"}, 5);
  std::vector<InstantObservations> frames;
  for (size_t i = 0; i < poses.size(); ++i)
    frames.push_back(solve_test::Project(truth.body, truth.tags, rig, poses[i], 0, 1));
  SubjectCalibrationOptions options = AllTags();
  options.max_iterations = 0;
  const SubjectCalibration c = CalibrateSubject(truth.subject, rig, frames, poses, options);
  std::printf("exact projections with the truth subject: rms %.3g px over %d sightings\n", c.stats.rms_px_before,
              c.stats.sightings);
  EXPECT_GT(c.stats.sightings, 5 * 40);
  EXPECT_LT(c.stats.rms_px_before, 1e-9);
}

// What the tags can fix and what they cannot: a joint's centre only where the joint turns (the
// built-in motions never turn the midtarsal, so the hindfoot's scale, which places it, rests on its
// prior), and a segment's tags only up to a turn of them all about its joint (an end segment: hand,
// skull, foot) or about its bone (a limb): the joint rotations absorb that, so only the prior on the
// mounts decides it. The tag checks therefore use what is invariant under those turns: each tag's
// distance from its segment's joint centre (where that joint turns), the distances between the tags of one segment, and
// the rotations between them.
TEST(SubjectCalibration, RecoversScalesAndMounts) {
  const calib::Rig rig = calib::ExampleRig("studio4");
  const Truth truth =
      MakeTruth(synth::DrawSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected, 11, LargeVariation()));
  const hanim::Skeleton& skeleton = truth.body.skeleton();
  const std::vector<hanim::Pose> truth_poses = MotionSamples(skeleton, {"squat", "arms", "rom"}, 8);
  const std::vector<InstantObservations> frames = Observe(truth, rig, truth_poses);
  const std::vector<hanim::Pose> start = NominalPoses(rig, frames, truth_poses);
  std::vector<bool> turns(skeleton.num_joints(), false);
  for (const hanim::Pose& p : truth_poses) {
    for (int j = 0; j < skeleton.num_joints(); ++j) turns[j] = turns[j] || p.rotations[j].vec().norm() > 0.01;
  }

  const SubjectCalibration c = CalibrateSubject(Nominal(), rig, frames, start, AllTags());
  std::printf("%d frames, %d sightings, %d iterations (converged %d), %.2f s; rms %.3f px before, %.3f px after\n",
              c.stats.frames, c.stats.sightings, c.stats.iterations, c.stats.converged, c.stats.seconds,
              c.stats.rms_px_before, c.stats.rms_px_after);
  EXPECT_TRUE(c.stats.converged);
  // Measured 6.7 px before and 0.406 px after: the noise's 0.3 * sqrt(2) = 0.424 px per corner, less
  // what the fit absorbs.
  EXPECT_GT(c.stats.rms_px_before, 10 * c.stats.rms_px_after);
  EXPECT_NEAR(c.stats.rms_px_after, kSigmaPx * std::sqrt(2.0), 0.03);

  const hanim::Body body = hanim::MakeBody(c.subject);
  const hanim::Body nominal_body = hanim::MakeBody(Nominal());
  // Joint centres at rest relative to the root's, of the joints that turn: measured at most 1.9 mm
  // off (the nominal body: up to 80 mm).
  const auto centres = RestCentres(body), truth_centres = RestCentres(truth.body),
             nominal_centres = RestCentres(nominal_body);
  double max_centre_mm = 0, max_nominal_mm = 0;
  for (int j = 0; j < body.num_joints(); ++j) {
    if (!turns[j]) continue;
    max_centre_mm = std::max(max_centre_mm, 1e3 * (centres[j] - truth_centres[j]).norm());
    max_nominal_mm = std::max(max_nominal_mm, 1e3 * (nominal_centres[j] - truth_centres[j]).norm());
  }
  EXPECT_LT(max_centre_mm, 3.0);

  // Scales of the segments with a child joint that turns: measured at most 0.016 off (the pelvis,
  // whose sigma is 0.018: the sacrum carries no tag), every one within 1.1 of its sigma.
  double max_scale_error = 0, max_scale_off = 0;
  for (const SegmentScaleEstimate& s : c.scales) {
    int j = 0;
    while (j < skeleton.num_joints() && skeleton.joints()[j].segment != s.segment) ++j;
    ASSERT_LT(j, skeleton.num_joints()) << s.segment;
    const std::vector<int> children = skeleton.Children(j);
    if (std::none_of(children.begin(), children.end(), [&](int k) { return turns[k]; })) continue;
    const double error = std::abs(s.scale - truth.body.segment_scales()[j]);
    max_scale_error = std::max(max_scale_error, error);
    max_scale_off = std::max(max_scale_off, std::abs(1 - truth.body.segment_scales()[j]));
    std::printf("  %-10s scale %.4f (sigma %.4f), truth %.4f\n", s.segment.c_str(), s.scale, s.sigma,
                truth.body.segment_scales()[j]);
    EXPECT_LT(error, 3 * s.sigma) << s.segment;
  }
  EXPECT_LT(max_scale_error, 0.02);

  const std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, c.subject.markers);
  const std::vector<hanim::PlacedTag> nominal_tags = hanim::PlaceTags(nominal_body, Nominal().markers);
  struct Shape {
    double joint_mm = 0, pair_mm = 0, pair_deg = 0;
  };
  const auto shape_error = [&](const hanim::Body& b, const std::vector<hanim::PlacedTag>& placed) {
    Shape e;
    for (const TagMountEstimate& m : c.mounts) {
      const int j = truth.tags[m.tag].joint;
      const auto& est = placed[m.tag].T_rest_tag;
      const auto& tru = truth.tags[m.tag].T_rest_tag;
      if (turns[j]) {
        e.joint_mm = std::max(e.joint_mm, 1e3 * std::abs((est.translation - b.center(j)).norm() -
                                                         (tru.translation - truth.body.center(j)).norm()));
      }
      for (const TagMountEstimate& other : c.mounts) {
        if (truth.tags[other.tag].joint != j || other.tag == m.tag) continue;
        const auto& est2 = placed[other.tag].T_rest_tag;
        const auto& tru2 = truth.tags[other.tag].T_rest_tag;
        e.pair_mm = std::max(e.pair_mm, 1e3 * std::abs((est.translation - est2.translation).norm() -
                                                       (tru.translation - tru2.translation).norm()));
        e.pair_deg = std::max(
            e.pair_deg,
            (est.rotation.conjugate() * est2.rotation).angularDistance(tru.rotation.conjugate() * tru2.rotation) /
                kDeg);
      }
    }
    return e;
  };
  const Shape shape = shape_error(body, tags), nominal_shape = shape_error(nominal_body, nominal_tags);
  std::printf(
      "joint centres: max %.2f mm off (nominal %.2f mm); scales with a turning child: max %.4f off (truth up "
      "to %.3f from 1); tags (%zu): distance to their joint max %.2f mm off (nominal %.2f), between tags of a "
      "segment %.2f mm (nominal %.2f), %.2f deg (nominal %.2f)\n",
      max_centre_mm, max_nominal_mm, max_scale_error, max_scale_off, c.mounts.size(), shape.joint_mm,
      nominal_shape.joint_mm, shape.pair_mm, nominal_shape.pair_mm, shape.pair_deg, nominal_shape.pair_deg);
  EXPECT_EQ(c.mounts.size(), truth.tags.size());
  // Measured 6.2 mm (a hindfoot tag: the ankle turns in few of the frames), 4.4 mm and 1.2 deg.
  EXPECT_LT(shape.joint_mm, 8.0);
  EXPECT_LT(shape.pair_mm, 6.0);
  EXPECT_LT(shape.pair_deg, 2.0);
}

// Consecutive frames of a walk at 25 fps in which camera c saw the subject offset_ms[c] late: its
// frame stamped t shows the pose at t + offset (sampled from the motion at 1 kHz, so exactly).
TEST(SubjectCalibration, RecoversCameraTimeOffsets) {
  const calib::Rig rig = calib::ExampleRig("studio4");
  const Truth truth = MakeTruth(synth::DrawSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected, 5));
  const hanim::Motion walk = hanim::BuiltinMotion("walk", truth.body.skeleton(), 1.2, 1000);
  const int offset_ms[4] = {0, 8, -5, 12};
  std::vector<InstantObservations> frames;
  std::vector<hanim::Pose> truth_poses;
  for (int i = 0; i < 24; ++i) {
    const int t_ms = 40 * i + 20;
    InstantObservations frame;
    frame.instant = i;
    frame.t_ns = int64_t{1'000'000} * t_ms;
    for (int c = 0; c < 4; ++c) {
      calib::Rig one;
      one.cameras = {rig.cameras[c]};
      InstantObservations seen =
          solve_test::Project(truth.body, truth.tags, one, walk.frames.at(t_ms + offset_ms[c]), kSigmaPx, 1000 * i + c);
      for (TagSighting& s : seen.sightings) {
        s.rig_camera = c;
        frame.sightings.push_back(s);
      }
    }
    frames.push_back(frame);
    truth_poses.push_back(walk.frames.at(t_ms));
  }
  const std::vector<hanim::Pose> start = NominalPoses(rig, frames, truth_poses);
  SubjectCalibrationOptions options = AllTags();
  options.estimate_time_offsets = true;
  const SubjectCalibration c = CalibrateSubject(Nominal(), rig, frames, start, options);
  std::printf("%d frames, %d sightings, %d iterations, %.2f s; rms %.3f px before, %.3f px after\n", c.stats.frames,
              c.stats.sightings, c.stats.iterations, c.stats.seconds, c.stats.rms_px_before, c.stats.rms_px_after);
  ASSERT_EQ(c.time_offset_s.size(), 4u);
  ASSERT_EQ(c.time_offset_sigma_s.size(), 4u);
  EXPECT_EQ(c.time_offset_s[0], 0);
  EXPECT_EQ(c.time_offset_sigma_s[0], 0);
  // Measured 8.20, -5.10 and 12.33 ms at sigmas of 0.05-0.06 ms: the error (up to 0.33 ms, more
  // than the sigmas say) is the velocity's, a central difference over +-40 ms held fixed.
  for (int k = 1; k < 4; ++k) {
    std::printf("  camera %d: %.2f ms (sigma %.2f ms), truth %d ms\n", k, 1e3 * c.time_offset_s[k],
                1e3 * c.time_offset_sigma_s[k], offset_ms[k]);
    EXPECT_NEAR(1e3 * c.time_offset_s[k], offset_ms[k], 0.5) << k;
    EXPECT_GT(c.time_offset_sigma_s[k], 0) << k;
    EXPECT_LT(c.time_offset_sigma_s[k], 0.2e-3) << k;
  }
  EXPECT_LT(c.stats.rms_px_after, 0.5);  // measured 0.439 px (3.41 px before)
}

TEST(SubjectCalibration, RejectsTooFewFramesAndMismatchedSizes) {
  const calib::Rig rig = calib::ExampleRig("studio4");
  const hanim::Subject nominal = Nominal();
  const Truth truth = MakeTruth(nominal);
  const std::vector<hanim::Pose> poses = MotionSamples(truth.body.skeleton(), {"squat"}, 8);
  std::vector<InstantObservations> frames = Observe(truth, rig, poses);
  // Only 4 frames with min_sightings sightings: the others see 3 tags.
  for (size_t i = 4; i < frames.size(); ++i) frames[i].sightings.resize(3);
  EXPECT_THROW(CalibrateSubject(nominal, rig, frames, poses, AllTags()), std::runtime_error);
  std::vector<hanim::Pose> fewer = poses;
  fewer.pop_back();
  EXPECT_THROW(CalibrateSubject(nominal, rig, frames, fewer, AllTags()), std::invalid_argument);
}

TEST(SubjectCalibration, HeldScalesAndMountsStayNominal) {
  const calib::Rig rig = calib::ExampleRig("studio4");
  const Truth truth = MakeTruth(synth::DrawSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected, 3));
  const std::vector<hanim::Pose> poses = MotionSamples(truth.body.skeleton(), {"arms"}, 5);
  const std::vector<InstantObservations> frames = Observe(truth, rig, poses);
  SubjectCalibrationOptions options = AllTags();
  options.estimate_scales = false;
  options.estimate_mounts = false;
  const SubjectCalibration c = CalibrateSubject(Nominal(), rig, frames, NominalPoses(rig, frames, poses), options);
  EXPECT_EQ(c.subject, Nominal());
  EXPECT_TRUE(c.scales.empty());
  ASSERT_FALSE(c.mounts.empty());
  for (const TagMountEstimate& m : c.mounts) {
    EXPECT_EQ(m.moved_mm, 0);
    EXPECT_EQ(m.position_sigma_mm, 0);
  }
  EXPECT_EQ(c.time_offset_s, std::vector<double>(4, 0.0));
  // With the subject held, the joint problem is the per-frame pose solves the start came from:
  // measured 3.891 px both (the subject's mounting errors; the noise is 0.3 px).
  EXPECT_NEAR(c.stats.rms_px_after, c.stats.rms_px_before, 1e-3 * c.stats.rms_px_before);
}

TEST(SubjectCalibrationOptions, CheckNamesTheFieldOfABadValue) {
  using test_util::CheckMessageWith;
  EXPECT_EQ(test_util::CheckMessage(SubjectCalibrationOptions{}), "");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.scale_sigma = 0; }),
            "SubjectCalibrationOptions::scale_sigma = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.mount_position_sigma_m = -0.01; }),
            "SubjectCalibrationOptions::mount_position_sigma_m = -0.01: must be positive");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.mount_rotation_sigma_rad = 0; }),
            "SubjectCalibrationOptions::mount_rotation_sigma_rad = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.time_offset_sigma_s = 0; }),
            "SubjectCalibrationOptions::time_offset_sigma_s = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.max_frames = 4; }),
            "SubjectCalibrationOptions::max_frames = 4: must be at least 5 (the calibration needs 5 frames)");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.min_corner_sigma_px = 0; }),
            "SubjectCalibrationOptions::min_corner_sigma_px = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.huber_sigmas = 0; }),
            "SubjectCalibrationOptions::huber_sigmas = 0: must be positive");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.max_iterations = -1; }),
            "SubjectCalibrationOptions::max_iterations = -1: must not be negative");
  EXPECT_EQ(CheckMessageWith<SubjectCalibrationOptions>([](auto& o) { o.num_threads = 0; }),
            "SubjectCalibrationOptions::num_threads = 0: must be at least 1");
}

TEST(SubjectCalibration, RefusesOptionsThatFailTheirCheckBeforeAnyWork) {
  SubjectCalibrationOptions options;
  options.huber_sigmas = 0;
  try {
    CalibrateSubject(Nominal(), calib::ExampleRig("studio4"), {}, {}, options);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "SubjectCalibrationOptions::huber_sigmas = 0: must be positive");
  }
}

}  // namespace
}  // namespace hanimcap::solve
