// SightingCost's hand-written Jacobian against Ceres' numeric differentiation, on the manifold the
// solver uses, for the longest LOA 1 chain (root to the toes) and a camera with distortion.
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include "calib/example_rigs.h"
#include "hanim/builtin_motions.h"
#include "hanim/subject.h"
#include "solve/sighting_cost.h"
#include "synth/subject_variation.h"

namespace solve {
namespace {

TEST(SightingCost, JacobianMatchesNumericDifferentiation) {
  const hanim::Subject subject = synth::NominalSubject(hanim::DefaultMarkerSet(), 1, hanim::Table::kCorrected);
  const hanim::Body body = hanim::MakeBody(subject);
  const std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, subject.markers);
  const calib::Rig rig = calib::ExampleRig("studio4");
  hanim::Pose pose = hanim::BuiltinMotion("walk", body.skeleton(), 2, 30).frames.at(17);
  for (int tag = 0; tag < static_cast<int>(tags.size()); tag += 7) {
    SCOPED_TRACE("tag " + std::to_string(tag));
    // Observed corners some pixels off, with a correlated whitening, so that every term counts.
    std::array<Eigen::Vector2d, 4> observed;
    std::array<Eigen::Matrix2d, 4> whitening;
    for (int k = 0; k < 4; ++k) {
      observed[k] = Eigen::Vector2d(640 + 3 * k, 360 - 2 * k);
      whitening[k] << 2.0, 0.3, 0.0, 1.5;
    }
    const SightingCost cost(body, tags[tag], rig.cameras[1], observed, whitening);
    ASSERT_EQ(cost.parameter_block_sizes().size(), cost.chain().size() + 1);

    std::vector<double*> blocks{pose.root_translation.data()};
    for (int j : cost.chain()) blocks.push_back(pose.rotations[j].coeffs().data());
    ceres::EigenQuaternionManifold quaternion;
    std::vector<const ceres::Manifold*> manifolds(blocks.size(), &quaternion);
    manifolds[0] = nullptr;
    ceres::NumericDiffOptions options;
    const ceres::GradientChecker checker(&cost, &manifolds, options);
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(blocks.data(), 1e-7, &results)) << results.error_log;
    EXPECT_LT(results.maximum_relative_error, 1e-7);
  }
}

}  // namespace
}  // namespace solve
