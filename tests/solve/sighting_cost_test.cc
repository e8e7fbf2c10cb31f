// SightingCost's hand-written Jacobian against central differences on the manifold the solver uses
// (the quaternions' tangent spaces, through ceres::EigenQuaternionManifold), for chains up to the
// longest of LOA 1 (root to the toes) and a camera with distortion. The differences are taken here
// rather than by ceres::GradientChecker, whose results hold Eigen matrices allocated inside libceres
// and freed by the test: under AddressSanitizer the two disagree on Eigen's aligned allocation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include "calib/example_rigs.h"
#include "hanim/builtin_motions.h"
#include "hanim/subject.h"
#include "solve/sighting_cost.h"
#include "synth/subject_variation.h"

namespace hanimcap::solve {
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
    const int n = static_cast<int>(blocks.size());
    std::vector<std::vector<double>> jacobians(n);
    std::vector<double*> jacobian_ptrs(n);
    for (int b = 0; b < n; ++b) {
      jacobians[b].assign(8 * cost.parameter_block_sizes()[b], 0);
      jacobian_ptrs[b] = jacobians[b].data();
    }
    std::array<double, 8> residuals;
    ASSERT_TRUE(cost.Evaluate(blocks.data(), residuals.data(), jacobian_ptrs.data()));

    const ceres::EigenQuaternionManifold quaternion;
    constexpr double kStep = 1e-6;
    double worst_relative = 0;
    for (int b = 0; b < n; ++b) {
      constexpr int tangent = 3;  // the translation, or a quaternion's tangent space
      const int ambient = cost.parameter_block_sizes()[b];
      // The analytic Jacobian on the tangent space: J_ambient * PlusJacobian (the identity for the
      // translation).
      std::vector<double> plus_jacobian(ambient * tangent, 0);
      if (b == 0) {
        for (int i = 0; i < 3; ++i) plus_jacobian[i * 3 + i] = 1;
      } else {
        ASSERT_TRUE(quaternion.PlusJacobian(blocks[b], plus_jacobian.data()));
      }
      for (int d = 0; d < tangent; ++d) {
        const std::vector<double> saved(blocks[b], blocks[b] + ambient);
        std::array<std::array<double, 8>, 2> r;
        for (int side = 0; side < 2; ++side) {
          double delta[3] = {0, 0, 0};
          delta[d] = side == 0 ? kStep : -kStep;
          if (b == 0) {
            blocks[b][d] = saved[d] + delta[d];
          } else {
            ASSERT_TRUE(quaternion.Plus(saved.data(), delta, blocks[b]));
          }
          ASSERT_TRUE(cost.Evaluate(blocks.data(), r[side].data(), nullptr));
          std::copy(saved.begin(), saved.end(), blocks[b]);
        }
        for (int i = 0; i < 8; ++i) {
          const double numeric = (r[0][i] - r[1][i]) / (2 * kStep);
          double analytic = 0;
          for (int a = 0; a < ambient; ++a) analytic += jacobians[b][i * ambient + a] * plus_jacobian[a * tangent + d];
          worst_relative = std::max(worst_relative, std::abs(analytic - numeric) / std::max(1.0, std::abs(numeric)));
        }
      }
    }
    // Central differences of a smooth function at a 1e-6 step: truncation ~1e-12 of the second
    // derivative, rounding ~1e-16 / 1e-6 of the residual (hundreds): agreement to ~1e-7 (measured
    // 7e-9 to 9e-8 over these tags).
    std::printf("tag %d, %d blocks: worst relative difference %.1e\n", tag, n, worst_relative);
    EXPECT_LT(worst_relative, 1e-6) << "block sizes " << n;
  }
}

}  // namespace
}  // namespace hanimcap::solve
