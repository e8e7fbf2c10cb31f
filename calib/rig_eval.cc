#include "calib/rig_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

namespace hanimcap::calib {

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

constexpr double kDegPerRad = 180 / std::numbers::pi;

// The rotation R maximising sum b_i^T R a_i, i.e. trace(R H^T) with H = sum b_i a_i^T (Kabsch):
// the one nearest H in the Frobenius norm.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& H) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  return U * Eigen::Vector3d(1, 1, (U * V.transpose()).determinant()).asDiagonal() * V.transpose();
}

// The grid of ProjectionDifference along one axis: pixel centres 0 .. size - 1, step <= 16 px.
std::vector<double> GridPositions(int size) {
  constexpr double kStepPx = 16;
  const int n = std::max(1, static_cast<int>(std::ceil((size - 1) / kStepPx))) + 1;
  std::vector<double> at(n);
  for (int i = 0; i < n; ++i) at[i] = i * (size - 1.0) / (n - 1);
  return at;
}

void EvaluateFloor(const Rig& truth, const Rig& estimate, RigEvaluation* eval) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const RigCamera& est : estimate.cameras) {
    sum += truth.cameras[truth.Find(est.camera.name)].T_world_cam.linear() * est.T_world_cam.linear().transpose();
  }
  const Eigen::Matrix3d R = NearestRotation(sum);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d up_est = R * up;
  eval->floor_tilt_deg = std::atan2(up.cross(up_est).norm(), up.dot(up_est)) * kDegPerRad;
  // Swing-twist: the twist about +Y is the quaternion's (w, y) part.
  const Eigen::Quaterniond q(R);
  eval->heading_err_deg = 2 * std::atan2(std::abs(q.y()), std::abs(q.w())) * kDegPerRad;
}

}  // namespace

ProjectionDiff ProjectionDifference(const Camera& truth, const Camera& estimate) {
  if (truth.width != estimate.width || truth.height != estimate.height) {
    throw std::invalid_argument("projection difference: camera " + truth.name + " is " + std::to_string(truth.width) +
                                "x" + std::to_string(truth.height) + " in the truth but " +
                                std::to_string(estimate.width) + "x" + std::to_string(estimate.height) +
                                " in the estimate");
  }
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> rays;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (const double v : GridPositions(truth.height)) {
    for (const double u : GridPositions(truth.width)) {
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d t, e;
      if (!UnprojectPixel(truth, uv, &t)) continue;
      pixels.push_back(uv);
      rays.push_back(t.normalized());
      if (UnprojectPixel(estimate, uv, &e)) H += e.normalized() * rays.back().transpose();
    }
  }
  if (H.isZero()) {
    throw std::invalid_argument("projection difference: no pixel of camera " + truth.name +
                                " unprojects through both the truth and the estimate");
  }
  ProjectionDiff diff;
  diff.R_estimate_truth = NearestRotation(H);
  diff.num_pixels = static_cast<int>(pixels.size());
  double sum2 = 0;
  for (size_t k = 0; k < pixels.size(); ++k) {
    Eigen::Vector2d uv;
    if (!ProjectPoint(estimate, diff.R_estimate_truth * rays[k], &uv)) {
      diff.max_px = diff.rms_px = std::numeric_limits<double>::infinity();
      return diff;
    }
    const double d = (uv - pixels[k]).norm();
    diff.max_px = std::max(diff.max_px, d);
    sum2 += d * d;
  }
  diff.rms_px = std::sqrt(sum2 / pixels.size());
  return diff;
}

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
    e.rotation_err_deg = Eigen::AngleAxisd(tru.T_world_cam.linear().transpose() * T_est.linear()).angle() * kDegPerRad;
    const ProjectionDiff diff = ProjectionDifference(a, b);
    e.projection_err_px = diff.max_px;
    e.projection_rms_px = diff.rms_px;
    eval.cameras.push_back(e);
  }
  EvaluateFloor(truth, estimate, &eval);
  return eval;
}

}  // namespace hanimcap::calib
