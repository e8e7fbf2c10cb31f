// The covariance of the parameters many frames share (subject calibration's scales, mount
// corrections and time offsets) at a least-squares solution, marginalised over the per-frame ones
// (the poses). No residual touches two frames' poses, so they are eliminated from the normal
// equations J^T J frame by frame (the Schur complement) and only the shared part is inverted: far
// faster than ceres::Covariance's sparse QR of the whole Jacobian.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace ceres {
class Problem;
}

namespace hanimcap::solve {

// The covariance of the blocks `shared` of `problem` at its current values, marginalised over the
// blocks of every frame (`frames[f]`: frame f's blocks; no residual may touch two frames' blocks).
// The Jacobian is the robust-loss-corrected one, as Ceres' covariance has it. Sets (*offsets)[k] to
// the row of shared[k]; returns an empty matrix when the normal equations are (numerically) singular.
Eigen::MatrixXd SharedCovariance(ceres::Problem& problem, const std::vector<std::vector<double*>>& frames,
                                 const std::vector<double*>& shared, int num_threads, std::vector<int>* offsets);

}  // namespace hanimcap::solve
