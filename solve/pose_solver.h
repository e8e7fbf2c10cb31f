// The pose of an H-Anim body at one instant from the tag corners all cameras saw: root translation,
// root rotation and one rotation per joint, whose forward kinematics put the tags' corners where
// they were seen. One Ceres problem per frame: the reprojection error of every corner through its
// camera's lens model (distortion included), whitened by the detector's covariance, under a robust
// loss; soft joint limits; a weak prior toward a predicted pose. Automatic differentiation runs
// through hanim's templated forward kinematics; each frame starts from the previous one's pose.
#pragma once

#include <vector>

#include "calib/rig.h"
#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/pose.h"
#include "solve/instant_observations.h"
#include "solve/joint_limits.h"
#include "solve/sighting_cost.h"

namespace ceres {
class Problem;
}

namespace hanimcap::solve {

struct PoseSolverOptions {
  // Residuals are in units of the detector's sigma (each corner whitened by its covariance, whose
  // sigma is floored at min_corner_sigma_px: the detector's can be optimistic). The Huber loss
  // turns linear at huber_sigmas, so that a wrong tag cannot pull the skeleton.
  double min_corner_sigma_px = 0.05;
  double huber_sigmas = 3.0;
  // The prior toward `prior` in Solve (the prediction from previous frames): each joint rotation's
  // angle from the prediction, and the root translation, at these sigmas. Weak: it only holds what
  // the tags do not see (a joint without tags, a frame with few observations).
  double prior_rotation_sigma_rad = 0.5;
  double prior_translation_sigma_m = 0.2;
  // Above LOA 1 a chain holds joints no tag tells apart (an LOA 1 marker set has no tag between the
  // five lumbar vertebrae): each joint LOA 1 lacks is pulled toward identity at this sigma, so that
  // the bend goes to the LOA 1 joints of its chain and the extra ones move only where tags demand.
  double extra_joint_sigma_rad = 0.1;
  // Soft joint limits (solve/joint_limits.h): beyond a limit the residual grows at this sigma.
  double joint_limit_sigma_rad = 0.05;
  int max_iterations = 50;
  double function_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  int num_threads = 1;

  // Throws std::invalid_argument naming the field for a sigma or huber_sigmas that is not positive,
  // a negative max_iterations or tolerance, or num_threads below 1.
  void Check() const;
};

struct PoseSolveStats {
  int sightings = 0;  // tags used
  int corners = 0;
  int cameras = 0;  // cameras that saw at least one tag
  int iterations = 0;
  bool converged = false;
  double rms_px = 0;   // over all corners, after the solve
  int outliers = 0;    // corners whose whitened residual exceeds huber_sigmas after the solve
  double seconds = 0;  // wall time of the solve
};

// The sighting residuals one frame added to a problem, to measure the fit after the solve.
struct FrameResiduals {
  std::vector<const SightingCost*> costs;    // owned by the problem
  std::vector<std::vector<double*>> blocks;  // each cost's parameter blocks
};

struct ReprojectionStats {
  int corners = 0;
  int outliers = 0;  // whitened residual above huber_sigmas, or behind the camera
  double rms_px = 0;
};

class PoseSolver {
 public:
  // `tags` = hanim::PlaceTags(body, markers), indexed as TagSighting::tag. Throws
  // std::invalid_argument for options that fail Check() or a tag on a joint the body lacks.
  PoseSolver(hanim::Body body, std::vector<hanim::PlacedTag> tags, calib::Rig rig,
             const PoseSolverOptions& options = {});

  // Solves one frame from `start` (warm start; usually the previous frame's pose). `prior`, when
  // given, is the weak prior's centre. Writes the solution to *pose (which may be `start`).
  PoseSolveStats Solve(const InstantObservations& instant, const hanim::Pose& start, const hanim::Pose* prior,
                       hanim::Pose* pose) const;

  // The pieces Solve is built of, for problems over several frames (the smoothing pass): the joints
  // whose rotation a frame's tags move (the chains from the root to their segments), and the frame's
  // residuals (sightings, joint limits, the pelvis gauge; no prior) over the root translation block
  // and one quaternion block per joint (Eigen's order), which it puts on the quaternion manifold
  // where `moved`. Throws std::out_of_range for a sighting of a tag or camera the solver lacks.
  std::vector<bool> MovedJoints(const InstantObservations& instant) const;
  FrameResiduals AddFrameResiduals(const InstantObservations& instant, const std::vector<bool>& moved,
                                   double* translation, std::vector<Eigen::Vector4d>* q, ceres::Problem* problem) const;
  ReprojectionStats Reprojection(const FrameResiduals& residuals) const;

  const hanim::Body& body() const { return body_; }
  const std::vector<hanim::PlacedTag>& tags() const { return tags_; }
  const calib::Rig& rig() const { return rig_; }
  const PoseSolverOptions& options() const { return options_; }

 private:
  hanim::Body body_;
  std::vector<hanim::PlacedTag> tags_;
  calib::Rig rig_;
  PoseSolverOptions options_;
  std::vector<JointLimit> limits_;
  std::vector<bool> beyond_loa1_;  // per joint: LOA 1 has no joint of its name
};

}  // namespace hanimcap::solve
