// The random parts of a render: the subject drawn from a seed, sensor noise, timestamps and drops,
// poses between frames, motion blur; and the body surface's promise to the tags.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "synth/figure.h"
#include "synth/frame_timing.h"
#include "synth/intersect.h"
#include "synth/motion_sampling.h"
#include "synth/sensor.h"
#include "synth/studio.h"
#include "synth/subject_variation.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

const hanim::MarkerSet& Markers() {
  static const hanim::MarkerSet m = hanim::DefaultMarkerSet();
  return m;
}

TEST(DrawSubject, IsFixedBySeedAndVariesWithIt) {
  const hanim::Subject a = synth::DrawSubject(Markers(), 1, hanim::Table::kCorrected, 42);
  const hanim::Subject b = synth::DrawSubject(Markers(), 1, hanim::Table::kCorrected, 42);
  const hanim::Subject c = synth::DrawSubject(Markers(), 1, hanim::Table::kCorrected, 43);
  EXPECT_EQ(a, b);
  EXPECT_NE(a.segment_scales, c.segment_scales);
  EXPECT_EQ(a.markers.tags.size(), Markers().tags.size());
  for (const auto& [segment, scale] : a.segment_scales) {
    // 2.5 sigma of height times 2.5 sigma of the segment times the asymmetry, at most.
    EXPECT_GT(scale, 0.8) << segment;
    EXPECT_LT(scale, 1.2) << segment;
  }
  // Left and right differ by the small asymmetry only.
  EXPECT_NEAR(a.segment_scales.at("l_thigh"), a.segment_scales.at("r_thigh"), 0.04);
}

TEST(DrawSubject, MountErrorsHaveTheDocumentedSpread) {
  synth::SubjectVariationOptions o;
  double position2 = 0, tilt2 = 0, turn2 = 0;
  int n = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const hanim::Subject s = synth::DrawSubject(Markers(), 1, hanim::Table::kCorrected, seed, o);
    for (size_t i = 0; i < s.markers.tags.size(); ++i) {
      const hanim::TagMount& drawn = s.markers.tags[i];
      const hanim::TagMount& nominal = Markers().tags[i];
      const Eigen::Vector3d d = drawn.offset - nominal.offset;
      EXPECT_NEAR(d.dot(nominal.normal.normalized()), 0, 1e-12);  // along the skin
      position2 += d.squaredNorm() / 2;                           // two in-plane axes
      tilt2 +=
          std::pow(std::acos(std::clamp(drawn.normal.normalized().dot(nominal.normal.normalized()), -1.0, 1.0)), 2) / 2;
      turn2 += std::pow(drawn.rotation - nominal.rotation, 2);
      EXPECT_GE(drawn.standoff, 0.0005);
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(position2 / n), o.mount_position_sigma, 0.1 * o.mount_position_sigma);
  EXPECT_NEAR(std::sqrt(tilt2 / n), o.mount_tilt_sigma, 0.1 * o.mount_tilt_sigma);
  EXPECT_NEAR(std::sqrt(turn2 / n), o.mount_rotation_sigma, 0.1 * o.mount_rotation_sigma);
}

// No tag is ever inside its own segment at rest: every point of its printed square is on or
// outside the solids of that segment (a tag the marker set puts deeper is lifted, and says so).
TEST(BodySurface, NoTagSinksIntoItsOwnSegment) {
  for (uint64_t seed : {0, 1, 2}) {
    const hanim::Subject subject =
        seed == 0 ? synth_test::DefaultSubject() : synth::DrawSubject(Markers(), 1, hanim::Table::kCorrected, seed);
    const synth::Figure f = synth::MakeFigure(subject);
    ASSERT_EQ(f.lifts.size(), f.tags.size());
    for (size_t t = 0; t < f.tags.size(); ++t) {
      EXPECT_NEAR(f.subject.markers.tags[t].standoff, subject.markers.tags[t].standoff + f.lifts[t], 1e-15);
      const double h = f.patterns[t].half_extent;
      for (int i = 0; i <= 8; ++i) {
        for (int k = 0; k <= 8; ++k) {
          const Eigen::Vector3d p = f.tags[t].T_rest_tag * Eigen::Vector3d(h * (i / 4.0 - 1), h * (k / 4.0 - 1), 0);
          for (const synth::Solid& s : f.solids) {
            if (s.joint == f.tags[t].joint) {
              ASSERT_GE(synth::SolidDistance(s, p), 0) << "tag " << t << " seed " << seed;
            }
          }
        }
      }
    }
    // Every segment of LOA 1 but the root's has a body.
    std::vector<bool> has(f.body.num_joints(), false);
    for (const synth::Solid& s : f.solids) has[s.joint] = true;
    for (int j = 1; j < f.body.num_joints(); ++j) EXPECT_TRUE(has[j]) << f.body.skeleton().joints()[j].segment;
  }
}

TEST(Sensor, LevelsAndNoise) {
  std::vector<float> radiance(200000, 0.5f);
  radiance[0] = 0;
  radiance[1] = 1;
  radiance[2] = 2;  // clips
  synth::SensorOptions o;
  o.read_noise = 0;
  o.shot_noise_gain = 0;
  synth::Rng rng(1);
  std::vector<uint8_t> gray;
  synth::Expose(radiance, o, rng, &gray);
  EXPECT_EQ(gray[0], 10);
  EXPECT_EQ(gray[1], 225);
  EXPECT_EQ(gray[2], 255);
  EXPECT_EQ(gray[3], 118);  // 10 + 215 / 2 = 117.5, rounded to even

  o.read_noise = 2;
  o.shot_noise_gain = 0.05;
  synth::Expose(radiance, o, rng, &gray);
  double mean = 0, var = 0;
  for (size_t i = 3; i < gray.size(); ++i) mean += gray[i];
  mean /= double(gray.size() - 3);
  for (size_t i = 3; i < gray.size(); ++i) var += (gray[i] - mean) * (gray[i] - mean);
  var /= double(gray.size() - 3);
  EXPECT_NEAR(mean, 117.5, 0.05);
  // read noise^2 + gain * signal + rounding (1/12)
  EXPECT_NEAR(var, 4 + 0.05 * 107.5 + 1.0 / 12, 0.2);
}

TEST(FrameTiming, OffsetsJitterAndDrops) {
  synth::TimingOptions o;
  o.drop_probability = 0.1;
  const auto lines = synth::PlanFrames(3, 3000, 30, o, 5);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[2].frames[77].t_ns, synth::PlanFrames(3, 3000, 30, o, 5)[2].frames[77].t_ns);
  int drops = 0;
  for (const auto& line : lines) {
    EXPECT_LE(std::abs(line.clock_offset), o.clock_offset_max);
    double jitter2 = 0;
    for (size_t k = 0; k < line.frames.size(); ++k) {
      const auto& f = line.frames[k];
      EXPECT_EQ(f.t_true_ns, std::llround(k * 1e9 / 30));
      const double err = (f.t_ns - o.clock_start_ns - f.t_true_ns) * 1e-9 - line.clock_offset;
      jitter2 += err * err;
      EXPECT_GE(f.host_t_ns - o.clock_start_ns - f.t_true_ns, std::llround(o.host_latency * 1e9));
      drops += f.dropped;
    }
    EXPECT_NEAR(std::sqrt(jitter2 / line.frames.size()), o.jitter_sigma, 0.1 * o.jitter_sigma);
  }
  EXPECT_NEAR(drops / 9000.0, 0.1, 0.015);
  EXPECT_NE(lines[0].clock_offset, lines[1].clock_offset);
}

TEST(MotionSampling, ExactAtFramesAndSlerpBetween) {
  const hanim::Motion m = hanim::WaveMotion(hanim::Skeleton::Build(1), 1, 10);
  const int j = hanim::Skeleton::Build(1).JointIndex("r_elbow");
  EXPECT_TRUE(synth::PoseAt(m, m.t_ns[3]).rotations[j].coeffs() == m.frames[3].rotations[j].coeffs());
  const hanim::Pose mid = synth::PoseAt(m, (m.t_ns[3] + m.t_ns[4]) / 2);
  const Eigen::Quaterniond expected = m.frames[3].rotations[j].slerp(0.5, m.frames[4].rotations[j]);
  EXPECT_LT(mid.rotations[j].angularDistance(expected), 1e-12);
  EXPECT_TRUE(synth::PoseAt(m, -5).rotations[j].coeffs() == m.frames.front().rotations[j].coeffs());
  EXPECT_TRUE(synth::PoseAt(m, m.t_ns.back() + 100).rotations[j].coeffs() == m.frames.back().rotations[j].coeffs());
}

// Motion blur averages sub-frames: of a still pose it changes nothing; of a moving arm, it smears.
TEST(MotionBlur, AveragesSubFrames) {
  calib::Rig rig;
  rig.cameras.push_back(synth_test::LookingCamera("c", 320, 240, 300, {0, 1.2, 3}, {0, 1.1, 0}));
  const synth::Studio studio = synth::MakeStudio(rig, synth_test::DefaultSubject(), 1);
  const hanim::Motion m = hanim::WaveMotion(studio.figure.body.skeleton(), 1, 30);
  const auto still = synth::RenderRadiance(studio, 0, {m.frames[5]});
  const auto still4 = synth::RenderRadiance(studio, 0, {m.frames[5], m.frames[5], m.frames[5], m.frames[5]});
  double diff = 0;
  for (size_t i = 0; i < still.size(); ++i) diff = std::max(diff, double(std::abs(still[i] - still4[i])));
  EXPECT_LT(diff, 1e-6);
  const auto blurred = synth::RenderRadiance(studio, 0, {m.frames[5], m.frames[8]});
  const auto a = synth::RenderRadiance(studio, 0, {m.frames[8]});
  for (size_t i = 0; i < still.size(); ++i) EXPECT_NEAR(blurred[i], 0.5f * (still[i] + a[i]), 1e-6);
}

}  // namespace
}  // namespace hanimcap
