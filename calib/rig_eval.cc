#include "calib/rig_eval.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

namespace calib {

namespace {

std::string Missing(const Rig& from, const Rig& in) {
  std::string names;
  for (const RigCamera& c : from.cameras) {
    if (in.Find(c.camera.name) < 0) names += (names.empty() ? "" : ", ") + c.camera.name;
  }
  return names;
}

// The rigid transform T minimising sum |T * estimate_i - truth_i|^2 over the camera centres.
Eigen::Isometry3d AlignCentres(const Rig& truth, const Rig& estimate) {
  const int n = static_cast<int>(estimate.cameras.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (int i = 0; i < n; ++i) {
    src.col(i) = estimate.cameras[i].T_world_cam.translation();
    dst.col(i) = truth.cameras[truth.Find(estimate.cameras[i].camera.name)].T_world_cam.translation();
  }
  // Collinear (or fewer than 3) centres leave the second singular value of the spread ~0.
  const Eigen::Matrix3Xd spread = src.colwise() - src.rowwise().mean();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3Xd>(spread).singularValues();
  if (n < 3 || !(sv(1) > 1e-6 * sv(0))) {
    throw std::invalid_argument("eval-rig: aligning the rigs needs 3 cameras whose centres are not on one line (" +
                                std::to_string(n) + " camera" + (n == 1 ? "" : "s") +
                                "); compare them in one world frame without the alignment");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = Eigen::umeyama(src, dst, false);
  return T;
}

}  // namespace

RigEvaluation EvaluateRig(const Rig& truth, const Rig& estimate, RigAlignment alignment) {
  const std::string extra = Missing(estimate, truth), missing = Missing(truth, estimate);
  if (!extra.empty() || !missing.empty()) {
    std::string message = "eval-rig: the rigs do not hold the same cameras:";
    if (!extra.empty()) message += " not in the true rig: " + extra + ";";
    if (!missing.empty()) message += " missing from the estimate: " + missing + ";";
    message.pop_back();
    throw std::invalid_argument(message);
  }
  RigEvaluation eval;
  eval.alignment = alignment;
  if (alignment == RigAlignment::kRigid) eval.T_true_estimate = AlignCentres(truth, estimate);
  for (const RigCamera& est : estimate.cameras) {
    const RigCamera& tru = truth.cameras[truth.Find(est.camera.name)];
    const Camera& a = tru.camera;
    const Camera& b = est.camera;
    if (a.width != b.width || a.height != b.height) {
      throw std::invalid_argument("eval-rig: camera " + a.name + " is " + std::to_string(a.width) + "x" +
                                  std::to_string(a.height) + " in the true rig but " + std::to_string(b.width) + "x" +
                                  std::to_string(b.height) + " in the estimate");
    }
    const Eigen::Isometry3d T_est = eval.T_true_estimate * est.T_world_cam;
    CameraError e;
    e.camera = a.name;
    e.focal_rel_err = std::max(std::abs(a.fx() - b.fx()) / a.fx(), std::abs(a.fy() - b.fy()) / a.fy());
    e.principal_point_err_px = std::hypot(a.cx() - b.cx(), a.cy() - b.cy());
    e.position_err_mm = 1000 * (T_est.translation() - tru.T_world_cam.translation()).norm();
    e.rotation_err_deg =
        Eigen::AngleAxisd(tru.T_world_cam.linear().transpose() * T_est.linear()).angle() * 180 / std::numbers::pi;
    eval.cameras.push_back(e);
  }
  return eval;
}

}  // namespace calib
