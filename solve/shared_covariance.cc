#include "solve/shared_covariance.h"

#include <algorithm>
#include <utility>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Cholesky>

namespace hanimcap::solve {

Eigen::MatrixXd SharedCovariance(ceres::Problem& problem, const std::vector<std::vector<double*>>& frames,
                                 const std::vector<double*>& shared, int num_threads, std::vector<int>* offsets) {
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.num_threads = num_threads;
  std::vector<int> frame_start;
  int col = 0;
  for (const std::vector<double*>& blocks : frames) {
    frame_start.push_back(col);
    for (double* b : blocks) {
      evaluate.parameter_blocks.push_back(b);
      col += problem.ParameterBlockTangentSize(b);
    }
  }
  const int shared_start = col;
  frame_start.push_back(col);
  offsets->clear();
  for (double* b : shared) {
    offsets->push_back(col - shared_start);
    evaluate.parameter_blocks.push_back(b);
    col += problem.ParameterBlockTangentSize(b);
  }
  const int ns = col - shared_start;
  ceres::CRSMatrix J;
  if (!problem.Evaluate(evaluate, nullptr, nullptr, nullptr, &J) || J.num_cols != col) return {};

  const size_t num_frames = frames.size();
  std::vector<Eigen::MatrixXd> H_ff(num_frames), H_fs(num_frames);
  for (size_t f = 0; f < num_frames; ++f) {
    const int nf = frame_start[f + 1] - frame_start[f];
    H_ff[f] = Eigen::MatrixXd::Zero(nf, nf);
    H_fs[f] = Eigen::MatrixXd::Zero(nf, ns);
  }
  Eigen::MatrixXd H_ss = Eigen::MatrixXd::Zero(ns, ns);
  std::vector<std::pair<int, double>> in_frame, in_shared;
  for (int r = 0; r < J.num_rows; ++r) {
    in_frame.clear();
    in_shared.clear();
    size_t f = 0;
    for (int k = J.rows[r]; k < J.rows[r + 1]; ++k) {
      const int c = J.cols[k];
      if (c >= shared_start) {
        in_shared.emplace_back(c - shared_start, J.values[k]);
      } else {
        f = std::upper_bound(frame_start.begin(), frame_start.end(), c) - frame_start.begin() - 1;
        in_frame.emplace_back(c - frame_start[f], J.values[k]);
      }
    }
    for (const auto& [a, va] : in_frame) {
      for (const auto& [b, vb] : in_frame) H_ff[f](a, b) += va * vb;
      for (const auto& [b, vb] : in_shared) H_fs[f](a, b) += va * vb;
    }
    for (const auto& [a, va] : in_shared) {
      for (const auto& [b, vb] : in_shared) H_ss(a, b) += va * vb;
    }
  }
  const auto regular = [](const Eigen::LDLT<Eigen::MatrixXd>& ldlt) {
    const Eigen::VectorXd d = ldlt.vectorD();
    return ldlt.info() == Eigen::Success && d.size() > 0 && d.minCoeff() > 1e-12 * d.maxCoeff();
  };
  for (size_t f = 0; f < num_frames; ++f) {
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H_ff[f]);
    if (!regular(ldlt)) return {};
    H_ss -= H_fs[f].transpose() * ldlt.solve(H_fs[f]);
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H_ss);
  if (!regular(ldlt)) return {};
  return ldlt.solve(Eigen::MatrixXd::Identity(ns, ns));
}

}  // namespace hanimcap::solve
