// What the per-frame pose solver and subject calibration share: the whitening of a detected corner,
// the prior on a joint rotation, and the solver's settings.
#pragma once

#include <stdexcept>
#include <string>

#include <ceres/rotation.h>
#include <ceres/solver.h>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "solve/pose_solver.h"

namespace hanimcap::solve {

// W with W^T W = cov^-1, so that |W e| is the error in sigmas; cov's eigenvalues are floored at
// min_sigma^2 (a detector's covariance can be optimistic, or zero when it has none). `where` names
// the caller, camera and tag in the message for a covariance that is not finite.
inline Eigen::Matrix2d CornerWhitening(const Eigen::Matrix2d& cov, double min_sigma, const char* where, int camera,
                                       int tag) {
  if (!cov.allFinite()) {
    throw std::invalid_argument(std::string(where) + ": corner covariance of tag " + std::to_string(tag) +
                                " in camera " + std::to_string(camera) + " is not finite");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(0.5 * (cov + cov.transpose()));
  const Eigen::Vector2d inv_sigma = eig.eigenvalues().cwiseMax(min_sigma * min_sigma).cwiseSqrt().cwiseInverse();
  return inv_sigma.asDiagonal() * eig.eigenvectors().transpose();
}

// A joint rotation's angle from a prior (as a rotation vector, in sigmas). Quaternion in Eigen's
// storage order (x, y, z, w).
struct RotationPriorCost {
  Eigen::Quaterniond prior_inverse;
  double sigma_rad = 0;

  template <typename T>
  bool operator()(const T* quaternion, T* residuals) const {
    const Eigen::Quaternion<T> d = prior_inverse.cast<T>() * Eigen::Map<const Eigen::Quaternion<T>>(quaternion);
    const T wxyz[4] = {d.w(), d.x(), d.y(), d.z()};  // Ceres' order
    ceres::QuaternionToAngleAxis(wxyz, residuals);
    for (int i = 0; i < 3; ++i) residuals[i] /= T(sigma_rad);
    return true;
  }
};

// Levenberg-Marquardt on sparse normal equations (a sighting touches few of the parameter blocks:
// 3-7 of a frame's 19, and a frame's sightings none of the other frames'), with the tolerances of
// `o`. The start is close (the previous frame, or a first solve per frame), close enough for
// Gauss-Newton steps: Ceres' default first trust region (1e4) damps them and takes more than twice
// the iterations from the previous frame; a failed step still shrinks the region.
inline ceres::Solver::Options PoseSolverCeresOptions(const PoseSolverOptions& o, int max_iterations, int num_threads) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.initial_trust_region_radius = 1e8;
  options.max_num_iterations = max_iterations;
  options.function_tolerance = o.function_tolerance;
  options.gradient_tolerance = o.gradient_tolerance;
  options.parameter_tolerance = o.parameter_tolerance;
  options.num_threads = num_threads;
  options.logging_type = ceres::SILENT;
  return options;
}

}  // namespace hanimcap::solve
