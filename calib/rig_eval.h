// How far a calibrated rig is from the true one (synthetic sessions, benchmarks): per camera, the
// errors of its intrinsics, of its projection and of its pose; for the rig, of its floor.
// `hanimcap eval-rig` prints them.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "calib/rig.h"

namespace hanimcap::calib {

struct CameraError {
  std::string camera;
  double focal_rel_err = 0;           // max(|fx - fx'| / fx, |fy - fy'| / fy), truth in the denominator
  double principal_point_err_px = 0;  // |(cx, cy) - (cx', cy')|
  double position_err_mm = 0;         // distance between the camera centres
  double rotation_err_deg = 0;        // angle of R_true^T R_estimate
  // How far the estimate's projection is from the truth's over the whole image (how the distortion
  // is judged), as mrcal's projection difference: see ProjectionDifference.
  double projection_err_px = 0;  // the largest difference
  double projection_rms_px = 0;  // the RMS difference over the grid
};

struct ProjectionDiff {
  double max_px = 0;
  double rms_px = 0;
  Eigen::Matrix3d R_estimate_truth = Eigen::Matrix3d::Identity();  // the fitted rotation
  int num_pixels = 0;                                              // grid pixels compared
};

// The difference between two cameras' projections of points at infinity (rays only: no camera
// translation enters), the way mrcal's projection_diff computes it. A grid of pixel centres spans
// the whole image, its edge pixels and corners included, (0, 0) to (width - 1, height - 1) at a
// step of at most 16 px (1280x720: 81 x 46). Each pixel is unprojected through `truth` to a unit
// ray r_t and through `estimate` to r_e. R is the rotation minimising sum |r_e - R r_t|^2 over the
// grid (Kabsch), because a small rotation of the camera and its intrinsics trade off (a principal
// point shift is mostly a rotation) and the rotation is an error of the pose, scored by
// rotation_err_deg. Only mostly: a 1 px shift on a 1280x720 pinhole of f = 800 px still differs by
// 0.48 px at the corners (0.20 px RMS) after the best rotation (tests/calib/rig_eval_test.cc). The difference at a
// pixel is |ProjectPoint(estimate, R r_t) - pixel|. Pixels that `truth` cannot unproject (outside its lens model's
// valid range) are left out; pixels that `estimate` cannot unproject are left out of the fit only. A ray that the
// estimate cannot project (behind it) makes the difference infinite. Throws std::invalid_argument when the image sizes
// differ or no grid pixel unprojects through both.
ProjectionDiff ProjectionDifference(const Camera& truth, const Camera& estimate);

enum class RigAlignment {
  kNone,  // the two rigs share a world frame (e.g. both from the floor)
  // The estimate is first moved by the rigid transform that best maps its camera centres onto the
  // true ones (least squares, Kabsch/Umeyama without scale). Rigid, not a similarity: calibration
  // takes the metric scale from the board's tag size, and a scale error (a board printed at the
  // wrong size) is an error of the rig that an alignment must not hide. Needs 3 cameras whose
  // centres are not on one line; otherwise a rotation about that line is undetermined.
  kRigid,
};

struct RigEvaluation {
  std::vector<CameraError> cameras;  // in the estimate's order
  RigAlignment alignment = RigAlignment::kNone;
  Eigen::Isometry3d T_true_estimate = Eigen::Isometry3d::Identity();  // the alignment applied
  // The floor: R is the rotation that best maps the estimate's world onto the true one by the
  // cameras' orientations, the rotation mean of R_true_c R_est_c^T over the cameras (their sum
  // projected onto SO(3)). It is always taken from the rigs as given, whatever `alignment`: an
  // alignment would absorb the very tilt measured here. So the figures mean something only when
  // both rigs place their world on the floor (+Y up), e.g. a rig calibrated with `--world floor`;
  // against a rig whose world is a camera's they measure that camera's orientation.
  double floor_tilt_deg = 0;  // the angle between the true +Y and R's image of the estimate's +Y
  // |angle| of R's twist about +Y, R = swing * twist with the swing about an axis in the floor (the
  // twist is the same in either order).
  double heading_err_deg = 0;
};

// Cameras are matched by name. Throws std::invalid_argument naming the cameras when the two rigs do
// not hold the same cameras, or when their image sizes differ, or when kRigid cannot align them.
RigEvaluation EvaluateRig(const Rig& truth, const Rig& estimate, RigAlignment alignment = RigAlignment::kNone);

}  // namespace hanimcap::calib
