// How far a calibrated rig is from the true one (synthetic sessions, benchmarks): per camera, the
// errors of its intrinsics and of its pose. `hanimcap eval-rig` prints them.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "calib/rig.h"

namespace calib {

struct CameraError {
  std::string camera;
  double focal_rel_err = 0;           // max(|fx - fx'| / fx, |fy - fy'| / fy), truth in the denominator
  double principal_point_err_px = 0;  // |(cx, cy) - (cx', cy')|
  double position_err_mm = 0;         // distance between the camera centres
  double rotation_err_deg = 0;        // angle of R_true^T R_estimate
};

enum class RigAlignment {
  kNone,   // the two rigs share a world frame (e.g. both from the floor)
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
};

// Cameras are matched by name. Throws std::invalid_argument naming the cameras when the two rigs do
// not hold the same cameras, or when their image sizes differ, or when kRigid cannot align them.
RigEvaluation EvaluateRig(const Rig& truth, const Rig& estimate, RigAlignment alignment = RigAlignment::kNone);

}  // namespace calib
