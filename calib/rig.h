// A rig: named cameras with their intrinsics and their poses in the world, and its file, rig.yaml
// (the project's own format, which calibration writes). World = the H-Anim frame (+Y up, +Z the
// subject's front, origin on the floor) unless the rig's description says otherwise.
#pragma once

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/camera.h"
#include "util/format_error.h"

namespace hanimcap::calib {

struct RigCamera {
  Camera camera;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();  // p_world = T_world_cam * p_cam

  // What calibration knows of its own accuracy; absent for a rig made by hand. The standard
  // deviations are in the order of Camera::intrinsics and Camera::distortion (for the fisheye
  // model the fifth entry is unused and 0).
  std::optional<std::array<double, 4>> intrinsics_std;
  std::optional<std::array<double, 5>> distortion_std;
  std::optional<double> rms_px;  // this camera's RMS reprojection error

  bool operator==(const RigCamera& other) const;
};

struct Rig {
  std::vector<RigCamera> cameras;
  // Metadata, written only when set.
  std::string created_by;        // e.g. "hanimcap 0.1.0 calibrate" (util::CreatedBy)
  std::string description;       // free text: what the rig is, what its world frame is
  std::optional<double> rms_px;  // overall RMS reprojection error of the calibration

  // Index of the camera with this name, or -1.
  int Find(std::string_view name) const;

  bool operator==(const Rig& other) const;
};

// Camera-frame point of a world point, and its pixel (false behind the camera).
Eigen::Vector3d WorldToCamera(const RigCamera& camera, const Eigen::Vector3d& p_world);
bool ProjectWorldPoint(const RigCamera& camera, const Eigen::Vector3d& p_world, Eigen::Vector2d* uv);

// T_world_cam of a camera at `eye` looking at `target`: its z axis points at the target, its y axis
// (down in the image) is as close to -up as it can be, x = y cross z. Throws std::invalid_argument
// when eye == target or the view direction is parallel to `up`.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up = Eigen::Vector3d::UnitY());

// Empty when R is a rotation (orthonormal to 1e-6, not a reflection), else what is wrong with it,
// for a reader's message. Every rig file format checks its poses with it.
std::string RotationError(const Eigen::Matrix3d& R);

// Bad rig input: names the file, the field (e.g. "cameras[2].intrinsics") and the line, and says
// what was expected. what() = "<source>:<line>: <field>: <message>".
using RigFormatError = util::FormatError;

// rig.yaml:
//   format: hanimcap-rig
//   version: 1
//   created_by: "..."           # optional
//   description: "..."          # optional
//   rms_px: 0.12                # optional
//   cameras:
//     - name: "cam0"
//       model: pinhole-radtan   # or fisheye-equidistant
//       image_size: [1280, 720]
//       intrinsics: [fx, fy, cx, cy]
//       distortion: [k1, k2, p1, p2, k3]        # fisheye-equidistant: [k1, k2, k3, k4]
//       T_world_cam:                            # 4x4, row-major (Kalibr's layout)
//         - [r00, r01, r02, tx]
//         - [r10, r11, r12, ty]
//         - [r20, r21, r22, tz]
//         - [0, 0, 0, 1]
//       intrinsics_std: [...]   # optional, 4 numbers
//       distortion_std: [...]   # optional, as many as distortion
//       rms_px: 0.1             # optional
// Numbers are written in the shortest form that reads back to the same double, so a write/read
// round trip is exact. Unknown keys are errors (a misspelt optional field would otherwise vanish).

// Throws RigFormatError (the source is `path`, or `source_name` for text).
Rig ReadRig(const std::string& path);
Rig ParseRig(const std::string& yaml, const std::string& source_name = "<rig>");

// Throws RigFormatError for a rig that would not read back (a NaN, a duplicate name, ...) and
// std::runtime_error when the file cannot be written; an existing file is replaced only by a
// complete new one.
std::string RigToYaml(const Rig& rig);
void WriteRig(const Rig& rig, const std::string& path);

}  // namespace hanimcap::calib
