#include "solve/subject_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <ceres/ceres.h>
#include <Eigen/Eigenvalues>

#include "hanim/markers.h"
#include "solve/residual_terms.h"
#include "solve/shared_covariance.h"
#include "solve/subject_problem.h"
#include "util/option_check.h"

namespace hanimcap::solve {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr char kWhere[] = "CalibrateSubject";

// The poses start the solve, one per frame.
void CheckOnePosePerFrame(const std::vector<InstantObservations>& instants, const std::vector<hanim::Pose>& poses) {
  if (instants.size() != poses.size()) {
    throw std::invalid_argument(std::string(kWhere) + ": " + std::to_string(instants.size()) + " frames but " +
                                std::to_string(poses.size()) + " poses; pass one pose per frame");
  }
}

// Every pose fits the subject's skeleton, every sighting names one of its tags and a rig camera.
void CheckFrames(const SubjectModel& model, const calib::Rig& rig, const std::vector<InstantObservations>& instants,
                 const std::vector<hanim::Pose>& poses) {
  const int n = model.body->num_joints();
  const int num_cameras = static_cast<int>(rig.cameras.size());
  const int num_tags = static_cast<int>(model.placed.size());
  for (size_t i = 0; i < instants.size(); ++i) {
    if (static_cast<int>(poses[i].rotations.size()) != n) {
      throw std::invalid_argument(std::string(kWhere) + ": pose " + std::to_string(i) + " has " +
                                  std::to_string(poses[i].rotations.size()) + " rotations, the subject's skeleton " +
                                  std::to_string(n) + " joints");
    }
    for (const TagSighting& s : instants[i].sightings) {
      if (s.tag < 0 || s.tag >= num_tags || s.rig_camera < 0 || s.rig_camera >= num_cameras) {
        throw std::out_of_range(std::string(kWhere) + ": frame " + std::to_string(instants[i].instant) +
                                " has a sighting of tag " + std::to_string(s.tag) + " in camera " +
                                std::to_string(s.rig_camera) + "; the subject has " + std::to_string(num_tags) +
                                " tags and the rig " + std::to_string(num_cameras) + " cameras");
      }
    }
  }
}

// Solves the joint problem from the given poses: the statistics, but for the time taken.
SubjectCalibrationStats SolveSubjectProblem(const SubjectCalibrationOptions& options, SubjectProblem* p) {
  SubjectCalibrationStats stats;
  stats.frames = static_cast<int>(p->frames.size());
  stats.sightings = static_cast<int>(p->residuals.size());
  stats.rms_px_before = ReprojectionRmsPx(*p);
  // Each frame's blocks touch only that frame's sightings, the shared ones (scales, mounts, time
  // offsets) many.
  const ceres::Solver::Options solver_options =
      PoseSolverCeresOptions(PoseSolverOptions{}, options.max_iterations, options.num_threads);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &p->problem, &summary);
  stats.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  stats.converged = summary.termination_type == ceres::CONVERGENCE;
  stats.rms_px_after = ReprojectionRmsPx(*p);
  return stats;
}

// The covariance of the estimated scales, mount corrections and time offsets (SharedCovariance).
// With the problem's priors the normal equations are regular; should a degenerate recording make
// them singular, it is empty and the sigmas stay 0.
struct EstimateCovariance {
  std::vector<double*> shared;  // the estimated blocks
  std::vector<int> offsets;     // each one's row
  Eigen::MatrixXd covariance;

  // The covariance block of shared block `block` (size `size`), or zeros without a covariance.
  Eigen::MatrixXd Of(const double* block, int size) const {
    const size_t k = std::find(shared.begin(), shared.end(), block) - shared.begin();
    if (covariance.size() == 0 || k == shared.size()) return Eigen::MatrixXd(Eigen::MatrixXd::Zero(size, size));
    return Eigen::MatrixXd(covariance.block(offsets[k], offsets[k], size, size));
  }
  double Sigma(const double* block) const { return std::sqrt(std::max(0.0, Of(block, 1)(0, 0))); }
};

// The estimated blocks (scales only where observable and estimated, mounts only when estimated) and
// their covariance, marginalised over the frames' poses.
EstimateCovariance CovarianceOfEstimates(const std::vector<bool>& observable, const SubjectCalibrationOptions& options,
                                         SubjectProblem* p) {
  std::vector<std::vector<double*>> frame_blocks(p->frames.size());
  for (size_t f = 0; f < p->frames.size(); ++f) {
    frame_blocks[f].push_back(p->frames[f].translation.data());
    for (size_t j = 0; j < p->frames[f].q.size(); ++j) {
      if (p->frames[f].free[j]) frame_blocks[f].push_back(p->frames[f].q[j].data());
    }
  }
  EstimateCovariance out;
  for (size_t j = 0; j < p->scales.size(); ++j) {
    if (p->scale_used[j] && observable[j] && options.estimate_scales) out.shared.push_back(&p->scales[j]);
  }
  for (size_t t = 0; t < p->mounts.size(); ++t) {
    if (p->tag_seen[t] && options.estimate_mounts) out.shared.push_back(p->mounts[t].data());
  }
  for (size_t c = 0; c < p->time_offsets.size(); ++c) {
    if (p->camera_timed[c]) out.shared.push_back(&p->time_offsets[c]);
  }
  out.covariance = SharedCovariance(p->problem, frame_blocks, out.shared, options.num_threads, &out.offsets);
  return out;
}

// Every estimated segment's scale, written into out->subject (estimate_scales only).
void ReadScales(const SubjectModel& model, const SubjectProblem& p, const std::vector<bool>& observable,
                const EstimateCovariance& covariance, SubjectCalibration* out) {
  for (size_t j = 0; j < p.scales.size(); ++j) {
    if (!p.scale_used[j] || !observable[j]) continue;
    const std::string& segment = model.body->skeleton().joints()[j].segment;
    out->subject.segment_scales[segment] = p.scales[j];
    out->scales.push_back({segment, p.scales[j], covariance.Sigma(&p.scales[j])});
  }
}

// Every seen tag's mount correction and, with estimate_mounts, its mount on the calibrated body
// (out->subject's, scales written) in out->subject.
void ReadMounts(const hanim::Subject& nominal, const SubjectModel& model, const SubjectProblem& p,
                const EstimateCovariance& covariance, const SubjectCalibrationOptions& options,
                SubjectCalibration* out) {
  const hanim::Body body = hanim::MakeBody(out->subject);
  const Eigen::Vector3d shift = body.center(0) - model.body->skeleton().joints()[0].center;
  const auto scale = [&](int j) { return p.scales[j]; };
  for (size_t t = 0; t < p.mounts.size(); ++t) {
    if (!p.tag_seen[t]) continue;
    const Eigen::Map<const Eigen::Vector3d> turn(p.mounts[t].data()), move(p.mounts[t].data() + 3);
    TagMountEstimate e;
    e.tag = static_cast<int>(t);
    e.moved_mm = 1e3 * move.norm();
    e.turned_deg = kDegPerRad * turn.norm();
    if (options.estimate_mounts) {
      const Eigen::Matrix3d position_cov = covariance.Of(p.mounts[t].data(), 6).bottomRightCorner<3, 3>();
      const Eigen::Vector3d variances = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(position_cov).eigenvalues();
      e.position_sigma_mm = 1e3 * std::sqrt(std::max(0.0, variances.maxCoeff()));
      const double angle = turn.norm();
      const Eigen::Quaterniond R =
          angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, turn / angle)) : Eigen::Quaterniond::Identity();
      const hanim::Rigid T_rest_tag{R * model.placed[t].T_rest_tag.rotation,
                                    model.tags[t].Centre<double>(scale) + move + shift};
      out->subject.markers.tags[t] = hanim::MountForPlacement(body, nominal.markers.tags[t], T_rest_tag);
    }
    out->mounts.push_back(e);
  }
}

// Every rig camera's time offset and its sigma (0 unless estimated).
void ReadTimeOffsets(const SubjectProblem& p, const EstimateCovariance& covariance, SubjectCalibration* out) {
  out->time_offset_s = p.time_offsets;
  out->time_offset_sigma_s.assign(p.time_offsets.size(), 0.0);
  for (size_t c = 0; c < p.time_offsets.size(); ++c) {
    if (p.camera_timed[c]) out->time_offset_sigma_s[c] = covariance.Sigma(&p.time_offsets[c]);
  }
}

}  // namespace

void SubjectCalibrationOptions::Check() const {
  util::CheckOption(scale_sigma > 0, "SubjectCalibrationOptions::scale_sigma", scale_sigma, "must be positive");
  util::CheckOption(mount_position_sigma_m > 0, "SubjectCalibrationOptions::mount_position_sigma_m",
                    mount_position_sigma_m, "must be positive");
  util::CheckOption(mount_rotation_sigma_rad > 0, "SubjectCalibrationOptions::mount_rotation_sigma_rad",
                    mount_rotation_sigma_rad, "must be positive");
  util::CheckOption(time_offset_sigma_s > 0, "SubjectCalibrationOptions::time_offset_sigma_s", time_offset_sigma_s,
                    "must be positive");
  util::CheckOption(max_frames >= 5, "SubjectCalibrationOptions::max_frames", max_frames,
                    "must be at least 5 (the calibration needs 5 frames)");
  util::CheckOption(min_corner_sigma_px > 0, "SubjectCalibrationOptions::min_corner_sigma_px", min_corner_sigma_px,
                    "must be positive");
  util::CheckOption(huber_sigmas > 0, "SubjectCalibrationOptions::huber_sigmas", huber_sigmas, "must be positive");
  util::CheckOption(max_iterations >= 0, "SubjectCalibrationOptions::max_iterations", max_iterations,
                    "must not be negative");
  util::CheckOption(num_threads >= 1, "SubjectCalibrationOptions::num_threads", num_threads, "must be at least 1");
}

SubjectCalibration CalibrateSubject(const hanim::Subject& nominal, const calib::Rig& rig,
                                    const std::vector<InstantObservations>& instants,
                                    const std::vector<hanim::Pose>& poses, const SubjectCalibrationOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  options.Check();
  CheckOnePosePerFrame(instants, poses);
  const hanim::Body nominal_body = hanim::MakeBody(nominal);
  const SubjectModel model = MakeSubjectModel(nominal_body, nominal.markers);
  CheckFrames(model, rig, instants, poses);
  const std::vector<int> chosen = ChooseFrames(instants, options);
  const std::vector<bool> observable = ObservableScales(model, instants, chosen, options);

  SubjectProblem problem(static_cast<int>(chosen.size()), nominal_body.segment_scales(),
                         static_cast<int>(model.placed.size()), static_cast<int>(rig.cameras.size()),
                         options.huber_sigmas);
  BuildSubjectProblem(model, rig, instants, poses, chosen, observable, options, &problem);
  SubjectCalibration out;
  out.stats = SolveSubjectProblem(options, &problem);
  const EstimateCovariance covariance = CovarianceOfEstimates(observable, options, &problem);

  out.subject = nominal;
  if (options.estimate_scales) ReadScales(model, problem, observable, covariance, &out);
  ReadMounts(nominal, model, problem, covariance, options, &out);
  ReadTimeOffsets(problem, covariance, &out);
  out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace hanimcap::solve
