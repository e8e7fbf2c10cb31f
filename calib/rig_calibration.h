// Multi-camera rig calibration: every camera's pose in the world (and optionally its intrinsics)
// from views of one AprilGrid board, by a bundle adjustment over all views at once.
//
// Views of several cameras at the same instant tie the cameras together. The initial poses come
// from PnP per view, a robust relative pose per camera pair and a spanning tree over the cameras
// (the pairs with the most shared instants first); then one Ceres problem refines each instant's
// board pose and each camera's pose (and intrinsics) against every corner, weighted by its
// covariance, with a Huber loss so that a few bad corners cannot pull the rig.
//
// World frame (options.world):
//   "floor": from the board lying flat on the floor, face up (the views whose seq is in
//     options.floor_seqs). The origin is the centre of the board's grid of black squares (where a
//     user puts the board: the middle of the capture area; BoardExtent / 2 in the board frame),
//     world +Y = board +z (up, out of the printed face), world +X = board +x, world +Z = -board y.
//     These axes are right-handed (x cross y = z in both frames). A user who wants the subject's
//     front (+Z) to face a camera lays the board with its top edge (board +y) away from it. The
//     floor's height is the board's printed face (a sheet of paper: < 1 mm). Every floor instant is
//     held to the floor plane (only its position on the floor and its turn about +Y are free), the
//     first one (by time) fixes the origin and the heading, so the board may be moved on the floor.
//   a camera's name: that camera's frame is the world (its T_world_cam is the identity).
// Metric scale comes from the board's tag size.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/board.h"
#include "calib/board_view.h"
#include "calib/camera.h"
#include "calib/rig.h"
#include "capture/frame_sync.h"

namespace hanimcap::calib {

struct RigCalibrationOptions {
  // Views of different cameras whose t_ns lie within this of an instant's first view show the board
  // at that instant (capture::GroupFramesByTime). Half a frame at 30 fps: cameras of one rig
  // run at one rate, and a frame period apart are two different instants.
  int64_t sync_tolerance_ns = capture::HalfFramePeriodNs(30);
  // "floor" or a camera's name; see the file comment.
  std::string world = "floor";
  // Sequence numbers (BoardView::seq) of the views that show the board flat on the floor, face up.
  // An instant is a floor instant when one of its views has such a seq. Only used with "floor".
  std::vector<uint64_t> floor_seqs;
  // Also refine every camera's intrinsics and distortion, from all cameras' views at once. Off here,
  // so that a caller holding trusted intrinsics keeps them; the session pipeline
  // (pipeline/session_calibration.h) turns it on, because views that several cameras share pin each
  // lens better than its own views do (docs/BENCHMARKS.md, "Calibration").
  bool refine_intrinsics = false;
  // With refine_intrinsics, the pinhole model's k3 too (IntrinsicsOptions::fit_k3); else it is held.
  bool fit_k3 = false;
  // The Huber loss switches from quadratic to linear at this many standard deviations of a
  // corner's covariance (a 2-D residual block; 3 sigma keeps 99 % of honest corners quadratic).
  double huber_sigmas = 3.0;
  // Ceres: Levenberg-Marquardt, dense Schur complement (the board poses are eliminated; the reduced
  // system is the cameras' poses and intrinsics, small).
  int max_iterations = 100;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  int num_threads = 1;
  // Standard deviations of the poses (and intrinsics) from the covariance of the solution. Costs
  // about as much as the solve.
  bool compute_covariance = true;

  // Check(): throws std::invalid_argument naming the field for a negative sync_tolerance_ns,
  // max_iterations, function_tolerance or parameter_tolerance, a huber_sigmas that is not positive,
  // or num_threads below 1. CalibrateRig calls it first.
  void Check() const;
};

struct RigCameraStatistics {
  std::string name;
  int num_views = 0;    // views in the bundle adjustment
  int num_corners = 0;  // corners in the bundle adjustment
  double rms_px = 0;    // sqrt(mean squared reprojection error), pixels
  // Standard deviations of the camera's centre (world axes, metres) and of a small rotation of
  // the camera about the world axes (radians), from Ceres' covariance; they assume the corners'
  // covariances are right (see variance_factor). Zero for the camera that is the world; nullopt
  // when not computed.
  std::optional<Eigen::Vector3d> position_std_m;
  std::optional<Eigen::Vector3d> rotation_std_rad;
};

struct RigCalibrationResult {
  // The calibrated cameras, in the order of the input cameras; with refine_intrinsics their
  // intrinsics_std and distortion_std are set; rms_px always.
  Rig rig;
  std::vector<RigCameraStatistics> cameras;  // as rig.cameras
  // Cameras left out, by name, and why ("shares no instant with the calibrated cameras (cam0, cam1)",
  // "no usable board view").
  std::vector<std::string> excluded_cameras;
  std::vector<std::string> excluded_reasons;  // as excluded_cameras

  int num_instants = 0;        // instants in the bundle adjustment
  int num_floor_instants = 0;  // of them on the floor
  int num_views = 0;
  int num_corners = 0;
  int num_pnp_failures = 0;  // views dropped because PnP failed
  double rms_px = 0;         // all corners
  // Sum of squared whitened residuals / (residuals - free parameters): about 1 when the corners'
  // covariances are right; the reported standard deviations scale with its square root.
  double variance_factor = 0;
  int iterations = 0;
  bool converged = false;
  std::string solver_report;  // ceres::Solver::Summary::BriefReport()
  std::vector<std::string> warnings;
};

// Throws std::invalid_argument for options that fail Check() and for input that cannot be
// calibrated (no views, a view of a camera
// that is not in `cameras`, an unknown world camera, a world camera that shares no instant with
// another camera, "floor" without floor views, a single camera without the floor), saying what to
// change.
RigCalibrationResult CalibrateRig(const Board& board, const std::vector<Camera>& cameras,
                                  const std::vector<BoardView>& views, const RigCalibrationOptions& options = {});

}  // namespace hanimcap::calib
