// The truth's visibility: a tag on the back of the torso is invisible from a camera in front; a tag
// that the forearm half covers is partly visible; the image agrees with the truth.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "hanim/markers.h"
#include "synth/studio.h"
#include "tests/synth/synth_test_util.h"

namespace hanimcap {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

hanim::TagMount Tag(int id, const char* site, const Eigen::Vector3d& normal,
                    const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  hanim::TagMount t;
  t.id = id;
  t.size = 0.06;
  t.site = site;
  t.normal = normal;
  t.offset = offset;
  return t;
}

struct Scene {
  synth::Studio studio;
  int front = -1, back = -1;  // tag indices
};

Scene MakeScene() {
  hanim::MarkerSet markers;
  markers.tags.push_back(Tag(1, "substernale", {0, 0, 1}));
  markers.tags.push_back(Tag(2, "rib10_midspine", {0, 0, -1}));
  markers.tags.push_back(Tag(3, "cervicale", {0, 0.15, -1}, {0, -0.07, 0}));
  calib::Rig rig;
  rig.cameras.push_back(synth_test::LookingCamera("front", 640, 480, 700, {0, 1.15, 2.2}, {0, 1.1, 0}, -0.05));
  hanim::Subject subject = synth::NominalSubject(markers, 1, hanim::Table::kCorrected);
  return {synth::MakeStudio(rig, subject, 1), 0, 1};
}

const synth::TagTruth* Find(const std::vector<synth::TagTruth>& truth, int tag) {
  for (const auto& t : truth) {
    if (t.tag == tag) return &t;
  }
  return nullptr;
}

// The right arm with the elbow bent 90 degrees and the forearm turned across the body, the upper
// arm raised forward by `flex`: as `flex` grows the forearm comes out of the belly and sweeps up
// in front of the chest.
hanim::Pose ArmAcross(const hanim::Skeleton& s, double flex) {
  hanim::Pose p = hanim::Pose::Identity(s.num_joints());
  p.rotations[s.JointIndex("r_shoulder")] =
      Eigen::AngleAxisd(-flex, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(88 * kDeg, Eigen::Vector3d::UnitY());
  p.rotations[s.JointIndex("r_elbow")] = Eigen::Quaterniond(Eigen::AngleAxisd(-90 * kDeg, Eigen::Vector3d::UnitX()));
  return p;
}

TEST(Visibility, BackTagsAreHiddenFromTheFront) {
  const Scene scene = MakeScene();
  const hanim::Pose rest = hanim::Pose::Identity(scene.studio.figure.body.num_joints());
  const auto truth = synth::TruthAt(scene.studio, 0, rest);
  const synth::TagTruth* front = Find(truth, 0);
  ASSERT_NE(front, nullptr);
  EXPECT_EQ(front->visibility, 1);
  for (int back : {1, 2}) {
    const synth::TagTruth* t = Find(truth, back);
    ASSERT_NE(t, nullptr) << back;  // in front of the camera's plane, so its corners are known
    EXPECT_EQ(t->visibility, 0) << back;
  }
}

TEST(Visibility, ForearmAcrossTheChestHalfCoversATag) {
  const Scene scene = MakeScene();
  const hanim::Skeleton& s = scene.studio.figure.body.skeleton();
  const auto visibility = [&](double flex) {
    return Find(synth::TruthAt(scene.studio, 0, ArmAcross(s, flex)), 0)->visibility;
  };
  // The pose of the sweep in which the forearm covers the tag closest to half.
  double flex = 0, best = 1;
  double lowest = 1;
  for (double f = 0; f <= 90 * kDeg; f += 1 * kDeg) {
    const double v = visibility(f);
    lowest = std::min(lowest, v);
    if (std::abs(v - 0.5) < std::abs(best - 0.5)) {
      best = v;
      flex = f;
    }
  }
  EXPECT_EQ(visibility(0), 1);  // the forearm still inside the belly
  EXPECT_LT(lowest, 0.5);
  const double v = visibility(flex);
  EXPECT_GT(v, 0.2);
  EXPECT_LT(v, 0.8);
  std::printf("forearm at %.0f deg: substernale tag visibility %.3f (lowest in the sweep %.3f)\n", flex / kDeg, v,
              lowest);

  // The image agrees: sampled over the tag's black square, the pixels show the black square
  // (dark) where the truth says it is visible and the forearm (skin, brighter) elsewhere. Compare
  // the dark fraction with the visibility.
  const hanim::Pose pose = ArmAcross(s, flex);
  const std::vector<float> radiance = synth::RenderRadiance(scene.studio, 0, {pose});
  const std::vector<synth::TagTruth> truth = synth::TruthAt(scene.studio, 0, pose);
  const synth::TagTruth* t = Find(truth, 0);
  const synth::TagPattern& pattern = scene.studio.figure.patterns[0];
  int dark = 0, black_cells = 0;
  // Points in the black square's cells that are black, mapped through the corners (the camera's
  // mild distortion bends them by far less than a cell).
  for (int r = 1; r < pattern.image_cells - 1; ++r) {
    for (int c = 1; c < pattern.image_cells - 1; ++c) {
      if (pattern.IsWhite(c, r)) continue;
      for (double fu : {0.3, 0.7}) {
        for (double fv : {0.3, 0.7}) {
          const double x = (c - 1 + fu) / 8, y = 1 - (r - 1 + fv) / 8;  // 0..1 across the black square, y up
          const Eigen::Vector2d uv = (1 - x) * (1 - y) * t->corners[0] + x * (1 - y) * t->corners[1] +
                                     x * y * t->corners[2] + (1 - x) * y * t->corners[3];
          const float value = radiance[size_t(std::lround(uv.y())) * 640 + size_t(std::lround(uv.x()))];
          ++black_cells;
          dark += value < 0.1f;
        }
      }
    }
  }
  EXPECT_NEAR(double(dark) / black_cells, v, 0.15);
}

}  // namespace
}  // namespace hanimcap
