#include "solve/sighting_cost.h"

#include <ceres/jet.h>

namespace hanimcap::solve {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

using Matrix34 = Eigen::Matrix<double, 3, 4>;

// Forward kinematics along the chain, hanim::SegmentTransforms' recursion: the world transform of
// the tag's segment. With `dq` and `centres`, also per chain joint what a corner's derivative needs:
// turning joint i by q <- exp(w) q (w a rotation vector in its parent's frame) turns everything below
// it by R_parent w about the joint's world centre, and for a change dq of the quaternion w =
// 2 vec(dq q^*); dq[i] maps dq to the world rotation vector R_parent w.
hanim::Rigid ChainTransform(const hanim::Body& body, const std::vector<int>& chain, double const* const* parameters,
                            std::vector<Matrix34>* dq, std::vector<Eigen::Vector3d>* centres) {
  hanim::Rigid world{Eigen::Quaterniond::Identity(), Eigen::Map<const Eigen::Vector3d>(parameters[0])};
  for (size_t i = 0; i < chain.size(); ++i) {
    const Eigen::Quaterniond q(Eigen::Map<const Eigen::Quaterniond>(parameters[i + 1]));
    const Eigen::Vector3d& c = body.center(chain[i]);
    if (dq) {
      Matrix34 vec_dq_qconj;  // vec(dq q^*) = w_q dq_v + v x dq_v - dq_w v
      vec_dq_qconj.leftCols<3>() = q.w() * Eigen::Matrix3d::Identity() + Skew(q.vec());
      vec_dq_qconj.col(3) = -q.vec();
      (*dq)[i] = 2.0 * world.rotation.toRotationMatrix() * vec_dq_qconj;
      (*centres)[i] = world * c;
    }
    world = world * hanim::Rigid{q, c - q * c};
  }
  return world;
}

}  // namespace

SightingCost::SightingCost(const hanim::Body& body, const hanim::PlacedTag& tag, const calib::RigCamera& camera,
                           const std::array<Eigen::Vector2d, 4>& observed,
                           const std::array<Eigen::Matrix2d, 4>& whitening)
    : body_(&body), camera_(&camera.camera), observed_(observed), whitening_(whitening) {
  chain_ = body.skeleton().ChainTo(tag.joint);
  const auto corners = hanim::TagCornersInTagFrame(tag.size);
  for (int k = 0; k < 4; ++k) corners_rest_[k] = tag.T_rest_tag * corners[k];
  const Eigen::Isometry3d T_cam_world = camera.T_world_cam.inverse();
  R_cam_world_ = T_cam_world.rotation();
  t_cam_world_ = T_cam_world.translation();
  set_num_residuals(8);
  mutable_parameter_block_sizes()->push_back(3);
  for (size_t i = 0; i < chain_.size(); ++i) mutable_parameter_block_sizes()->push_back(4);
}

bool SightingCost::Project(double const* const* parameters, std::array<Eigen::Vector2d, 4>* uv) const {
  const hanim::Rigid world = ChainTransform(*body_, chain_, parameters, nullptr, nullptr);
  for (int k = 0; k < 4; ++k) {
    if (!calib::ProjectPoint(*camera_, R_cam_world_ * (world * corners_rest_[k]) + t_cam_world_, &(*uv)[k]))
      return false;
  }
  return true;
}

bool SightingCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const size_t m = chain_.size();
  std::vector<Matrix34> dq(jacobians ? m : 0);
  std::vector<Eigen::Vector3d> centres(jacobians ? m : 0);
  const hanim::Rigid world = ChainTransform(*body_, chain_, parameters, jacobians ? &dq : nullptr, &centres);

  // The lens model differentiated by Jets over the camera-frame point only.
  using Jet = ceres::Jet<double, 3>;
  Jet intrinsics[4], distortion[5];
  for (int i = 0; i < 4; ++i) intrinsics[i] = Jet(camera_->intrinsics[i]);
  for (int i = 0; i < 5; ++i) distortion[i] = Jet(camera_->distortion[i]);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d p = world * corners_rest_[k];
    const Eigen::Vector3d pc = R_cam_world_ * p + t_cam_world_;
    const Jet pc_jet[3] = {Jet(pc.x(), 0), Jet(pc.y(), 1), Jet(pc.z(), 2)};
    Jet uv[2];
    if (!calib::ProjectPoint(camera_->model, intrinsics, distortion, pc_jet, uv)) return false;
    const Eigen::Vector2d error(uv[0].a - observed_[k].x(), uv[1].a - observed_[k].y());
    Eigen::Map<Eigen::Vector2d>(residuals + 2 * k) = whitening_[k] * error;
    if (!jacobians) continue;

    Eigen::Matrix<double, 2, 3> duv_dpc;
    duv_dpc.row(0) = uv[0].v.transpose();
    duv_dpc.row(1) = uv[1].v.transpose();
    const Eigen::Matrix<double, 2, 3> dr_dp = whitening_[k] * duv_dpc * R_cam_world_;
    if (jacobians[0])
      Eigen::Map<Eigen::Matrix<double, 8, 3, Eigen::RowMajor>>(jacobians[0]).middleRows<2>(2 * k) = dr_dp;
    for (size_t i = 0; i < m; ++i) {
      if (!jacobians[i + 1]) continue;
      // A world rotation vector w moves p by w x (p - centre) = [centre - p]_x w.
      Eigen::Map<Eigen::Matrix<double, 8, 4, Eigen::RowMajor>>(jacobians[i + 1]).middleRows<2>(2 * k) =
          dr_dp * Skew(centres[i] - p) * dq[i];
    }
  }
  return true;
}

}  // namespace hanimcap::solve
