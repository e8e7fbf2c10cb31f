#include "solve/triangulate.h"

#include "solve/joint_limits.h"
#include "solve/residual_terms.h"
#include "util/option_check.h"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Dense>
#include <Eigen/Geometry>

namespace hanimcap::solve {
namespace {

// The pixel of world point X (3 values of T) in `cam`; false behind the camera.
template <typename T>
bool ProjectWorld(const calib::RigCamera& cam, const T* X, T uv[2]) {
  const Eigen::Isometry3d T_cam_world = cam.T_world_cam.inverse();
  const Eigen::Matrix3d R = T_cam_world.rotation();
  const Eigen::Vector3d t = T_cam_world.translation();
  T p[3];
  for (int r = 0; r < 3; ++r) p[r] = T(R(r, 0)) * X[0] + T(R(r, 1)) * X[1] + T(R(r, 2)) * X[2] + T(t(r));
  T intrinsics[4], distortion[5];
  for (int i = 0; i < 4; ++i) intrinsics[i] = T(cam.camera.intrinsics[i]);
  for (int i = 0; i < 5; ++i) distortion[i] = T(cam.camera.distortion[i]);
  return calib::ProjectPoint(cam.camera.model, intrinsics, distortion, p, uv);
}

// One tag centre on its segment, through the chain of joints from the root down to the segment:
// p_world = T + L_root * ... * L_joint * p_rest with L_j = rotation R_j about centre C_j, which is
// hanim::SegmentTransforms written for the one chain the residual depends on.
class PointResidual {
 public:
  PointResidual(std::vector<Eigen::Vector3d> chain_centers, const Eigen::Vector3d& p_rest, const Eigen::Vector3d& seen,
                double sigma)
      : centers_(std::move(chain_centers)), p_rest_(p_rest), seen_(seen), sigma_(sigma) {}

  // params[0] = root translation; params[1 + i] = the quaternion (x, y, z, w) of chain joint i, root first.
  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    Eigen::Matrix<T, 3, 1> p = p_rest_.cast<T>();
    for (int i = static_cast<int>(centers_.size()) - 1; i >= 0; --i) {
      const Eigen::Map<const Eigen::Quaternion<T>> q(params[1 + i]);
      const Eigen::Matrix<T, 3, 1> c = centers_[i].cast<T>();
      p = q * (p - c) + c;
    }
    for (int k = 0; k < 3; ++k) residual[k] = (p[k] + params[0][k] - T(seen_[k])) / T(sigma_);
    return true;
  }

 private:
  std::vector<Eigen::Vector3d> centers_;
  Eigen::Vector3d p_rest_, seen_;
  double sigma_;
};

}  // namespace

void TriangulationOptions::Check() const {
  util::CheckOption(gauss_newton_steps >= 0, "TriangulationOptions::gauss_newton_steps", gauss_newton_steps,
                    "must not be negative");
  util::CheckOption(max_rms_px > 0, "TriangulationOptions::max_rms_px", max_rms_px, "must be positive");
}

void FitOptions::Check() const {
  util::CheckOption(point_sigma_m > 0, "FitOptions::point_sigma_m", point_sigma_m, "must be positive");
  util::CheckOption(huber_sigmas > 0, "FitOptions::huber_sigmas", huber_sigmas, "must be positive");
  util::CheckOption(prior_rotation_sigma_rad > 0, "FitOptions::prior_rotation_sigma_rad", prior_rotation_sigma_rad,
                    "must be positive");
  util::CheckOption(joint_limit_sigma_rad > 0, "FitOptions::joint_limit_sigma_rad", joint_limit_sigma_rad,
                    "must be positive");
  util::CheckOption(max_iterations >= 0, "FitOptions::max_iterations", max_iterations, "must not be negative");
}

TriangulatedPoint TriangulatePoint(const calib::Rig& rig, const std::vector<PointObservation>& observations,
                                   const TriangulationOptions& options) {
  options.Check();
  TriangulatedPoint out;
  std::vector<const PointObservation*> used;
  std::vector<Eigen::Vector2d> rays;
  for (const PointObservation& o : observations) {
    if (o.camera < 0 || o.camera >= static_cast<int>(rig.cameras.size()))
      throw std::invalid_argument("TriangulatePoint: camera index " + std::to_string(o.camera) +
                                  " is not in the rig (" + std::to_string(rig.cameras.size()) + " cameras)");
    Eigen::Vector2d xy;
    if (!calib::PixelToNormalized(rig.cameras[o.camera].camera, o.uv, &xy)) continue;
    used.push_back(&o);
    rays.push_back(xy);
  }
  out.cameras = static_cast<int>(used.size());
  if (out.cameras < 2) return out;

  // DLT: x (P row 2) - (P row 0) = 0 and y (P row 2) - (P row 1) = 0 per camera, P = [R | t] of
  // the world in the camera, solved for the homogeneous point by SVD.
  Eigen::MatrixXd A(2 * out.cameras, 4);
  for (int i = 0; i < out.cameras; ++i) {
    const Eigen::Matrix<double, 3, 4> P = rig.cameras[used[i]->camera].T_world_cam.inverse().matrix().topRows<3>();
    A.row(2 * i) = rays[i].x() * P.row(2) - P.row(0);
    A.row(2 * i + 1) = rays[i].y() * P.row(2) - P.row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h(3)) < 1e-12 * h.head<3>().norm()) return out;  // a point at infinity: parallel rays
  Eigen::Vector3d X = h.head<3>() / h(3);

  // Gauss-Newton on the pixel residuals, which the DLT (an algebraic error, blind to distortion)
  // does not minimise.
  using Jet = ceres::Jet<double, 3>;
  for (int step = 0; step <= options.gauss_newton_steps; ++step) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    double sum2 = 0;
    const Jet Xj[3] = {Jet(X.x(), 0), Jet(X.y(), 1), Jet(X.z(), 2)};
    for (const PointObservation* o : used) {
      Jet uv[2];
      if (!ProjectWorld(rig.cameras[o->camera], Xj, uv)) return out;  // behind a camera
      for (int k = 0; k < 2; ++k) {
        const double r = uv[k].a - o->uv[k];
        JtJ += uv[k].v * uv[k].v.transpose();
        Jtr += uv[k].v * r;
        sum2 += r * r;
      }
    }
    out.rms_px = std::sqrt(sum2 / out.cameras);
    if (step == options.gauss_newton_steps) break;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(JtJ);
    if (eig.eigenvalues()(0) < 1e-10 * eig.eigenvalues()(2)) return out;  // rays too close to parallel
    X -= JtJ.ldlt().solve(Jtr);
  }
  out.point = X;
  out.ok = true;
  return out;
}

bool TagCenterPixel(const calib::Camera& camera, const std::array<Eigen::Vector2d, 4>& corners, Eigen::Vector2d* uv) {
  std::array<Eigen::Vector3d, 4> h;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector2d xy;
    if (!calib::PixelToNormalized(camera, corners[k], &xy)) return false;
    h[k] = xy.homogeneous();
  }
  const Eigen::Vector3d center = h[0].cross(h[2]).cross(h[1].cross(h[3]));
  if (std::abs(center.z()) < 1e-12 * center.norm()) return false;
  return calib::ProjectPoint(camera, center / center.z(), uv);
}

std::vector<TagPoint> TriangulateTagCenters(const calib::Rig& rig, const InstantObservations& instant,
                                            const TriangulationOptions& options) {
  options.Check();
  std::vector<int> order;
  std::map<int, std::vector<PointObservation>> by_tag;
  for (const TagSighting& s : instant.sightings) {
    if (s.rig_camera < 0 || s.rig_camera >= static_cast<int>(rig.cameras.size()))
      throw std::invalid_argument("TriangulateTagCenters: frame " + std::to_string(instant.instant) +
                                  ": camera index " + std::to_string(s.rig_camera) + " is not in the rig (" +
                                  std::to_string(rig.cameras.size()) + " cameras)");
    PointObservation o{s.rig_camera, {}};
    if (!TagCenterPixel(rig.cameras[s.rig_camera].camera, s.corners, &o.uv)) continue;
    auto [it, inserted] = by_tag.try_emplace(s.tag);
    if (inserted) order.push_back(s.tag);
    it->second.push_back(o);
  }
  std::vector<TagPoint> out;
  for (int tag : order) {
    const std::vector<PointObservation>& obs = by_tag[tag];
    if (obs.size() < 2) continue;
    const TriangulatedPoint p = TriangulatePoint(rig, obs, options);
    if (p.ok && p.rms_px <= options.max_rms_px) out.push_back({tag, p});
  }
  return out;
}

FitStats FitSkeletonToPoints(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                             const std::vector<TagPoint>& points, const hanim::Pose& start, hanim::Pose* pose,
                             const FitOptions& options) {
  options.Check();
  const int n = body.num_joints();
  if (static_cast<int>(start.rotations.size()) != n)
    throw std::invalid_argument("FitSkeletonToPoints: the start pose has " + std::to_string(start.rotations.size()) +
                                " joint rotations, the body " + std::to_string(n) + " joints");
  Eigen::Vector3d translation = start.root_translation;
  std::vector<Eigen::Quaterniond> rotations = start.rotations;
  for (auto& q : rotations) q.normalize();

  ceres::Problem problem;
  std::vector<bool> in_problem(n, false);
  for (const TagPoint& tp : points) {
    if (tp.tag < 0 || tp.tag >= static_cast<int>(tags.size()))
      throw std::invalid_argument("FitSkeletonToPoints: tag index " + std::to_string(tp.tag) +
                                  " is not in the marker set (" + std::to_string(tags.size()) + " tags)");
    const hanim::PlacedTag& tag = tags[tp.tag];
    const std::vector<int> chain = body.skeleton().ChainTo(tag.joint);
    std::vector<Eigen::Vector3d> centers;
    std::vector<double*> blocks = {translation.data()};
    for (int j : chain) {
      centers.push_back(body.center(j));
      blocks.push_back(rotations[j].coeffs().data());
      if (!in_problem[j]) {
        in_problem[j] = true;
        problem.AddParameterBlock(rotations[j].coeffs().data(), 4, new ceres::EigenQuaternionManifold);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(
                                     new RotationPriorCost{rotations[j].conjugate(), options.prior_rotation_sigma_rad}),
                                 nullptr, rotations[j].coeffs().data());
      }
    }
    auto* cost = new ceres::DynamicAutoDiffCostFunction<PointResidual, 4>(new PointResidual(
        std::move(centers), tag.T_rest_tag.translation, tp.triangulated.point, options.point_sigma_m));
    cost->AddParameterBlock(3);
    for (size_t i = 0; i < chain.size(); ++i) cost->AddParameterBlock(4);
    cost->SetNumResiduals(3);
    problem.AddResidualBlock(cost, new ceres::HuberLoss(options.huber_sigmas), blocks);
  }

  // The pose solver's soft joint limits, so that both methods know the same anatomy: a limb whose
  // only triangulated tag leaves its twist free does not swing through the impossible.
  for (const JointLimit& limit : DefaultJointLimits(body.skeleton())) {
    if (!in_problem[limit.joint]) continue;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<JointLimitCost, 3, 4>(new JointLimitCost{limit, options.joint_limit_sigma_rad}),
        nullptr, rotations[limit.joint].coeffs().data());
  }

  FitStats stats;
  stats.points = static_cast<int>(points.size());
  if (!points.empty()) {
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = options.max_iterations;
    solver.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    stats.iterations = static_cast<int>(summary.iterations.size()) - 1;
    stats.converged = summary.termination_type == ceres::CONVERGENCE;
  }

  pose->root_translation = translation;
  pose->rotations = rotations;
  // The residual through hanim's own forward kinematics, which the chains above must reproduce.
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(body, *pose, &world);
  double sum2 = 0;
  for (const TagPoint& tp : points)
    sum2 += (world[tags[tp.tag].joint] * tags[tp.tag].T_rest_tag.translation - tp.triangulated.point).squaredNorm();
  if (!points.empty()) stats.rms_mm = 1e3 * std::sqrt(sum2 / points.size());
  return stats;
}

}  // namespace hanimcap::solve
