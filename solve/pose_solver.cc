#include "solve/pose_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "solve/joint_limits.h"
#include "solve/residual_terms.h"
#include "solve/sighting_cost.h"
#include "util/option_check.h"

namespace hanimcap::solve {
namespace {

struct TranslationPriorCost {
  Eigen::Vector3d prior;
  double sigma_m = 0;

  template <typename T>
  bool operator()(const T* translation, T* residuals) const {
    for (int i = 0; i < 3; ++i) residuals[i] = (translation[i] - T(prior[i])) / T(sigma_m);
    return true;
  }
};

}  // namespace

void PoseSolverOptions::Check() const {
  util::CheckOption(min_corner_sigma_px > 0, "PoseSolverOptions::min_corner_sigma_px", min_corner_sigma_px,
                    "must be positive");
  util::CheckOption(huber_sigmas > 0, "PoseSolverOptions::huber_sigmas", huber_sigmas, "must be positive");
  util::CheckOption(prior_rotation_sigma_rad > 0, "PoseSolverOptions::prior_rotation_sigma_rad",
                    prior_rotation_sigma_rad, "must be positive");
  util::CheckOption(prior_translation_sigma_m > 0, "PoseSolverOptions::prior_translation_sigma_m",
                    prior_translation_sigma_m, "must be positive");
  util::CheckOption(extra_joint_sigma_rad > 0, "PoseSolverOptions::extra_joint_sigma_rad", extra_joint_sigma_rad,
                    "must be positive");
  util::CheckOption(joint_limit_sigma_rad > 0, "PoseSolverOptions::joint_limit_sigma_rad", joint_limit_sigma_rad,
                    "must be positive");
  util::CheckOption(max_iterations >= 0, "PoseSolverOptions::max_iterations", max_iterations, "must not be negative");
  util::CheckOption(function_tolerance >= 0, "PoseSolverOptions::function_tolerance", function_tolerance,
                    "must not be negative");
  util::CheckOption(gradient_tolerance >= 0, "PoseSolverOptions::gradient_tolerance", gradient_tolerance,
                    "must not be negative");
  util::CheckOption(parameter_tolerance >= 0, "PoseSolverOptions::parameter_tolerance", parameter_tolerance,
                    "must not be negative");
  util::CheckOption(num_threads >= 1, "PoseSolverOptions::num_threads", num_threads, "must be at least 1");
}

PoseSolver::PoseSolver(hanim::Body body, std::vector<hanim::PlacedTag> tags, calib::Rig rig,
                       const PoseSolverOptions& options)
    : body_(std::move(body)), tags_(std::move(tags)), rig_(std::move(rig)), options_(options) {
  options_.Check();
  for (size_t t = 0; t < tags_.size(); ++t) {
    if (tags_[t].joint < 0 || tags_[t].joint >= body_.num_joints()) {
      throw std::invalid_argument("PoseSolver: tag " + std::to_string(t) + " rides on joint " +
                                  std::to_string(tags_[t].joint) + ", which the body (" +
                                  std::to_string(body_.num_joints()) + " joints) lacks; place the tags on this body");
    }
  }
  limits_ = DefaultJointLimits(body_.skeleton());
  const hanim::Skeleton loa1 = hanim::Skeleton::Build(1, body_.skeleton().table());
  for (const hanim::Joint& j : body_.skeleton().joints()) beyond_loa1_.push_back(loa1.JointIndex(j.name) < 0);
}

std::vector<bool> PoseSolver::MovedJoints(const InstantObservations& instant) const {
  std::vector<bool> moved(body_.num_joints(), false);
  for (const TagSighting& s : instant.sightings) {
    if (s.tag < 0 || s.tag >= static_cast<int>(tags_.size()) || s.rig_camera < 0 ||
        s.rig_camera >= static_cast<int>(rig_.cameras.size())) {
      throw std::out_of_range("PoseSolver: frame " + std::to_string(instant.instant) + " has a sighting of tag " +
                              std::to_string(s.tag) + " in camera " + std::to_string(s.rig_camera) +
                              "; the solver has " + std::to_string(tags_.size()) + " tags and " +
                              std::to_string(rig_.cameras.size()) + " cameras");
    }
    for (int j : body_.skeleton().ChainTo(tags_[s.tag].joint)) moved[j] = true;
  }
  return moved;
}

FrameResiduals PoseSolver::AddFrameResiduals(const InstantObservations& instant, const std::vector<bool>& moved,
                                             double* translation, std::vector<Eigen::Vector4d>* q,
                                             ceres::Problem* problem) const {
  // Owned by the problem (one object may serve many blocks: Ceres deletes each once).
  // Huber on a sighting's squared norm over its 4 corners: linear once their RMS whitened error
  // exceeds huber_sigmas, so a wrong tag (all four corners off) pulls with bounded force.
  auto* huber = new ceres::HuberLoss(2.0 * options_.huber_sigmas);
  auto* quaternion_manifold = new ceres::EigenQuaternionManifold;
  FrameResiduals out;
  for (const TagSighting& s : instant.sightings) {
    std::array<Eigen::Matrix2d, 4> whitening;
    for (int k = 0; k < 4; ++k)
      whitening[k] = CornerWhitening(s.corner_cov[k], options_.min_corner_sigma_px, "PoseSolver", s.rig_camera, s.tag);
    auto* cost = new SightingCost(body_, tags_[s.tag], rig_.cameras[s.rig_camera], s.corners, whitening);
    std::vector<double*> blocks{translation};
    for (int j : cost->chain()) blocks.push_back((*q)[j].data());
    problem->AddResidualBlock(cost, huber, blocks);
    out.costs.push_back(cost);
    out.blocks.push_back(std::move(blocks));
  }
  if (out.costs.empty()) delete huber;
  bool any_moved = false;
  for (size_t j = 0; j < moved.size(); ++j) {
    if (!moved[j]) continue;
    problem->AddParameterBlock((*q)[j].data(), 4, quaternion_manifold);
    any_moved = true;
  }
  if (!any_moved) delete quaternion_manifold;

  for (const JointLimit& limit : limits_) {
    if (!moved[limit.joint]) continue;
    problem->AddResidualBlock(new ceres::AutoDiffCostFunction<JointLimitCost, 3, 4>(
                                  new JointLimitCost{limit, options_.joint_limit_sigma_rad}),
                              nullptr, (*q)[limit.joint].data());
  }

  for (size_t j = 0; j < moved.size(); ++j) {
    if (!moved[j] || !beyond_loa1_[j]) continue;
    problem->AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(new RotationPriorCost{
                                  Eigen::Quaterniond::Identity(), options_.extra_joint_sigma_rad}),
                              nullptr, (*q)[j].data());
  }

  // At LOA 1 and 2 nothing rides on the HumanoidRoot itself, and it and the sacroiliac both turn
  // the pelvis: the root turned about the line from the sacroiliac's centre to vl5's, with those two
  // turning back, moves no segment, so no tag can fix that one freedom (and the prior would only
  // hold it where the previous instant left it, to drift as the subject turns). A weak pull of the
  // sacroiliac toward identity fixes it as the built-in motions and BVH have it: the pelvis turns
  // with the root. It leaves every segment where the tags put it.
  const int sacroiliac = body_.skeleton().JointIndex("sacroiliac");
  const bool root_carries_tags =
      std::any_of(tags_.begin(), tags_.end(), [](const hanim::PlacedTag& t) { return t.joint == 0; });
  if (sacroiliac >= 0 && moved[sacroiliac] && !root_carries_tags) {
    problem->AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(new RotationPriorCost{
                                  Eigen::Quaterniond::Identity(), options_.prior_rotation_sigma_rad}),
                              nullptr, (*q)[sacroiliac].data());
  }
  return out;
}

ReprojectionStats PoseSolver::Reprojection(const FrameResiduals& residuals) const {
  ReprojectionStats stats;
  double sum_sq = 0;
  for (size_t i = 0; i < residuals.costs.size(); ++i) {
    const SightingCost& cost = *residuals.costs[i];
    stats.corners += 4;
    std::array<Eigen::Vector2d, 4> uv;
    if (!cost.Project(residuals.blocks[i].data(), &uv)) {  // behind a camera: an outlier by any measure
      stats.outliers += 4;
      continue;
    }
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d e = uv[k] - cost.observed()[k];
      sum_sq += e.squaredNorm();
      stats.outliers += (cost.whitening()[k] * e).norm() > options_.huber_sigmas;
    }
  }
  stats.rms_px = stats.corners > 0 ? std::sqrt(sum_sq / stats.corners) : 0;
  return stats;
}

PoseSolveStats PoseSolver::Solve(const InstantObservations& instant, const hanim::Pose& start, const hanim::Pose* prior,
                                 hanim::Pose* pose) const {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = body_.num_joints();
  const auto check = [n](const hanim::Pose& p, const char* what) {
    if (static_cast<int>(p.rotations.size()) != n) {
      throw std::invalid_argument(std::string("PoseSolver::Solve: the ") + what + " pose has " +
                                  std::to_string(p.rotations.size()) + " rotations, the body " + std::to_string(n) +
                                  " joints");
    }
  };
  check(start, "start");
  if (prior) check(*prior, "prior");

  // A joint is free when a tag seen in this instant rides on its segment or below it; every other
  // joint keeps the prediction (the prior's rotation, or start's without one): nothing in this
  // instant says otherwise, and leaving it out keeps the problem small.
  const hanim::Pose held = prior ? *prior : start;
  const std::vector<bool> free = MovedJoints(instant);
  std::set<int> cameras;
  for (const TagSighting& s : instant.sightings) cameras.insert(s.rig_camera);

  // Parameter blocks: the root translation and one quaternion per joint, Eigen's storage order.
  Eigen::Vector3d translation = instant.sightings.empty() ? held.root_translation : start.root_translation;
  std::vector<Eigen::Vector4d> q(n);
  for (int j = 0; j < n; ++j) q[j] = (free[j] ? start.rotations[j] : held.rotations[j]).normalized().coeffs();

  ceres::Problem problem;
  const FrameResiduals residuals = AddFrameResiduals(instant, free, translation.data(), &q, &problem);
  if (prior && !instant.sightings.empty()) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TranslationPriorCost, 3, 3>(
                                 new TranslationPriorCost{prior->root_translation, options_.prior_translation_sigma_m}),
                             nullptr, translation.data());
    for (int j = 0; j < n; ++j) {
      if (!free[j]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 4>(new RotationPriorCost{
                                   prior->rotations[j].normalized().conjugate(), options_.prior_rotation_sigma_rad}),
                               nullptr, q[j].data());
    }
  }

  PoseSolveStats stats;
  stats.sightings = static_cast<int>(instant.sightings.size());
  stats.corners = 4 * stats.sightings;
  stats.cameras = static_cast<int>(cameras.size());
  if (!instant.sightings.empty()) {
    // Sparse normal equations: faster than dense ones here (a sighting touches few blocks).
    const ceres::Solver::Options solver_options =
        PoseSolverCeresOptions(options_, options_.max_iterations, options_.num_threads);
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    stats.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    stats.converged = summary.termination_type == ceres::CONVERGENCE;

    const ReprojectionStats r = Reprojection(residuals);
    stats.rms_px = r.rms_px;
    stats.outliers = r.outliers;
  }

  pose->root_translation = translation;
  pose->rotations.resize(n);
  for (int j = 0; j < n; ++j) pose->rotations[j] = Eigen::Quaterniond(q[j]).normalized();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

}  // namespace hanimcap::solve
