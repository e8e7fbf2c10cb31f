#include "solve/motion_smoothing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

namespace hanimcap::solve {
namespace {

// Weights that turn three samples at uneven times into a second difference per nominal frame^2:
// x'' h^2 = 2 h^2 [(x2 - x1) / h2 - (x1 - x0) / h1] / (h1 + h2), with h the nominal period.
struct Accel {
  double w0 = 1, w1 = -2, w2 = 1;
};

Accel AccelWeights(double h1, double h2, double h) {
  const double k = 2 * h * h / (h1 + h2);
  return {k / h1, -k / h1 - k / h2, k / h2};
}

// The rotation change from a to b, as a rotation vector in a's frame.
template <typename T>
Eigen::Matrix<T, 3, 1> Change(const T* a, const T* b) {
  const Eigen::Quaternion<T> d =
      Eigen::Map<const Eigen::Quaternion<T>>(a).conjugate() * Eigen::Map<const Eigen::Quaternion<T>>(b);
  const T wxyz[4] = {d.w(), d.x(), d.y(), d.z()};
  Eigen::Matrix<T, 3, 1> v;
  ceres::QuaternionToAngleAxis(wxyz, v.data());
  return v;
}

// A joint's angular acceleration at the middle of three frames: the change of its rotation's change.
// Comparing rotation vectors taken in two frames is the first-order (small-step) approximation,
// which is what a penalty on smoothness needs.
struct RotationAccelCost {
  Accel w;
  double sigma = 0;
  template <typename T>
  bool operator()(const T* q0, const T* q1, const T* q2, T* residuals) const {
    const Eigen::Matrix<T, 3, 1> a = Change(q0, q1) * T(-w.w0) + Change(q1, q2) * T(w.w2);
    for (int i = 0; i < 3; ++i) residuals[i] = a[i] / T(sigma);
    return true;
  }
};

struct TranslationAccelCost {
  Accel w;
  double sigma = 0;
  template <typename T>
  bool operator()(const T* x0, const T* x1, const T* x2, T* residuals) const {
    for (int i = 0; i < 3; ++i) residuals[i] = (T(w.w0) * x0[i] + T(w.w1) * x1[i] + T(w.w2) * x2[i]) / T(sigma);
    return true;
  }
};

struct FrameBlocks {
  Eigen::Vector3d translation;
  std::vector<Eigen::Vector4d> q;
};

// Refines frames [a, b) in one problem; results go to *out (indexed from a).
void SmoothWindow(const PoseSolver& solver, const std::vector<InstantObservations>& instants,
                  const SmoothingOptions& options, const std::vector<hanim::Pose>& poses, int a, int b,
                  double period_ns, std::vector<hanim::Pose>* out) {
  const int n = solver.body().num_joints();
  const int m = b - a;
  std::vector<FrameBlocks> blocks(m);
  std::vector<bool> moved(n, false);
  for (int i = 0; i < m; ++i) {
    blocks[i].translation = poses[a + i].root_translation;
    blocks[i].q.resize(n);
    for (int j = 0; j < n; ++j) blocks[i].q[j] = poses[a + i].rotations[j].normalized().coeffs();
    const std::vector<bool> seen = solver.MovedJoints(instants[a + i]);
    for (int j = 0; j < n; ++j) moved[j] = moved[j] || seen[j];
  }
  ceres::Problem problem;
  for (int i = 0; i < m; ++i) {
    // Every joint some frame of the window moves is free in every frame (the smoothness terms tie a
    // frame that does not see it to those that do); the others stay as solved.
    solver.AddFrameResiduals(instants[a + i], moved, blocks[i].translation.data(), &blocks[i].q, &problem);
    problem.AddParameterBlock(blocks[i].translation.data(), 3);
    for (int j = 0; j < n; ++j) {
      if (moved[j]) continue;
      problem.AddParameterBlock(blocks[i].q[j].data(), 4);
      problem.SetParameterBlockConstant(blocks[i].q[j].data());
    }
  }
  for (int i = 1; i + 1 < m; ++i) {
    const double h1 = static_cast<double>(instants[a + i].t_ns - instants[a + i - 1].t_ns);
    const double h2 = static_cast<double>(instants[a + i + 1].t_ns - instants[a + i].t_ns);
    const Accel w = AccelWeights(h1, h2, period_ns);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TranslationAccelCost, 3, 3, 3, 3>(
                                 new TranslationAccelCost{w, options.translation_accel_sigma_m}),
                             nullptr, blocks[i - 1].translation.data(), blocks[i].translation.data(),
                             blocks[i + 1].translation.data());
    for (int j = 0; j < n; ++j) {
      if (!moved[j]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationAccelCost, 3, 4, 4, 4>(
                                   new RotationAccelCost{w, options.rotation_accel_sigma_rad}),
                               nullptr, blocks[i - 1].q[j].data(), blocks[i].q[j].data(), blocks[i + 1].q[j].data());
    }
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.max_num_iterations = 20;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = solver.options().num_threads;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  out->resize(m);
  for (int i = 0; i < m; ++i) {
    hanim::Pose& p = (*out)[i];
    p.root_translation = blocks[i].translation;
    p.rotations.resize(n);
    for (int j = 0; j < n; ++j) p.rotations[j] = Eigen::Quaterniond(blocks[i].q[j]).normalized();
  }
}

}  // namespace

void SmoothMotion(const PoseSolver& solver, const std::vector<InstantObservations>& instants,
                  const SmoothingOptions& options, std::vector<hanim::Pose>* poses) {
  options.Check();
  if (poses->size() != instants.size()) throw std::invalid_argument("SmoothMotion: one pose per frame expected");
  const int total = static_cast<int>(instants.size());
  if (total < 3) return;
  std::vector<int64_t> steps;
  for (int i = 1; i < total; ++i) steps.push_back(instants[i].t_ns - instants[i - 1].t_ns);
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double period_ns = static_cast<double>(steps[steps.size() / 2]);

  const int window = std::min(options.window, total);
  const int stride = std::max(1, window / 2);
  std::vector<hanim::Pose> result = *poses;
  std::vector<int> depth(total, -1);  // how far from its window's edge each frame's result lies
  for (int a = 0;; a += stride) {
    const int start = std::min(a, total - window);
    std::vector<hanim::Pose> refined;
    SmoothWindow(solver, instants, options, *poses, start, start + window, period_ns, &refined);
    for (int i = 0; i < window; ++i) {
      const int k = start + i;
      // The sequence's own ends count as interior: nothing lies beyond them.
      const int from_left = start == 0 ? total : i;
      const int from_right = start + window == total ? total : window - 1 - i;
      const int d = std::min(from_left, from_right);
      if (d > depth[k]) {
        depth[k] = d;
        result[k] = refined[i];
      }
    }
    if (start + window >= total) break;
  }
  *poses = std::move(result);
}

}  // namespace hanimcap::solve
