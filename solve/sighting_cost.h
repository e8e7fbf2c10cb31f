// The pose solver's main residual: one tag seen by one camera, its four corners' reprojection error
// whitened by their covariance (8 residuals), over the parameter blocks that move it: the root
// translation (3), then the quaternion (Eigen's storage order x, y, z, w) of each joint on the chain
// from the root to the tag's segment.
//
// The Jacobian is written out rather than left to automatic differentiation: a corner's derivative
// with respect to a joint's rotation is the rigid-body one, (rotation axis) x (corner - joint centre),
// so forward kinematics runs once in doubles and only the lens model (3 -> 2) goes through ceres::Jet.
// Autodiff through the whole chain (up to 27 derivatives, 6 joints deep, per sighting) is an order
// of magnitude slower, beyond the solver's budget of 2 ms per frame. tests/solve/sighting_cost_test.cc
// checks this Jacobian against numeric differentiation.
#pragma once

#include <array>
#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>

#include "calib/rig.h"
#include "hanim/body.h"
#include "hanim/markers.h"

namespace hanimcap::solve {

class SightingCost final : public ceres::CostFunction {
 public:
  // `body` and `camera` must outlive the cost. `whitening[k]` is W with W^T W = corner k's inverse
  // covariance.
  SightingCost(const hanim::Body& body, const hanim::PlacedTag& tag, const calib::RigCamera& camera,
               const std::array<Eigen::Vector2d, 4>& observed, const std::array<Eigen::Matrix2d, 4>& whitening);

  // The joints whose quaternions are parameter blocks 1.. (block 0 is the root translation).
  const std::vector<int>& chain() const { return chain_; }
  const std::array<Eigen::Vector2d, 4>& observed() const { return observed_; }
  const std::array<Eigen::Matrix2d, 4>& whitening() const { return whitening_; }

  // Projected corners (pixels) for the parameter values; false when a corner is behind the camera.
  bool Project(double const* const* parameters, std::array<Eigen::Vector2d, 4>* uv) const;

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const hanim::Body* body_;
  std::vector<int> chain_;
  std::array<Eigen::Vector3d, 4> corners_rest_;  // in the humanoid rest coordinates of the tag's segment
  const calib::Camera* camera_;
  Eigen::Matrix3d R_cam_world_;
  Eigen::Vector3d t_cam_world_;
  std::array<Eigen::Vector2d, 4> observed_;
  std::array<Eigen::Matrix2d, 4> whitening_;
};

}  // namespace hanimcap::solve
