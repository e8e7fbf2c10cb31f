// Rigs in other tools' files: Kalibr's camchain.yaml and OpenCV FileStorage YAML. A hanimcap rig
// written in either reads back identical to the bit; files those tools wrote read too. hanimcap's
// own rig.yaml is in rig.h.
//
// Kalibr camchain.yaml (written and read with yaml-cpp; errors name file, line and field):
//   cam0:
//     camera_model: pinhole                      # the only model hanimcap has
//     intrinsics: [fu, fv, pu, pv]
//     distortion_model: radtan                   # [k1, k2, p1, p2]: no k3, see RigToKalibr
//                                                # or equidistant: [k1, k2, k3, k4] (fisheye)
//     distortion_coeffs: [...]
//     resolution: [width, height]
//     hanimcap: {...}                            # hanimcap's own, see below
//   cam1:
//     T_cn_cnm1: [[...], [...], [...], [0, 0, 0, 1]]   # camera n-1 coordinates -> camera n
//     ...
// Kalibr has no world frame. hanimcap writes, inside each camera's map (where Kalibr ignores keys
// it does not know; at the top level it would count them as cameras), a `hanimcap` map with the
// camera's `name` and exact `T_world_cam`, its optional `intrinsics_std`, `distortion_std`,
// `rms_px`, and in cam0's the rig's optional `created_by`, `description`, `rig_rms_px`. Reading a
// file that has them, T_cn_cnm1 must agree with them (to 1e-9); reading one without (Kalibr's own),
// the cameras are named cam0..camN, cam0's frame is the world and the description says so.
// Read and ignored: rostopic, cam_overlaps, T_cam_imu, timeshift_cam_imu (camchain-imucam.yaml).
//
// OpenCV FileStorage YAML (written and read with cv::FileStorage, whose doubles are exact):
//   %YAML:1.0
//   created_by, description, rms_px                    # optional, as in rig.yaml
//   cameras:
//     - name, model (pinhole-radtan | fisheye-equidistant), image_width, image_height,
//       camera_matrix (opencv-matrix 3x3), distortion_coefficients (1x5 k1 k2 p1 p2 k3 | 1x4 k1..k4),
//       R (3x3), T (3x1): world -> camera, x_cam = R x_world + T (solvePnP's convention),
//       hanimcap_T_world_cam (4x4, exact; when present R and T must agree with it to 1e-9),
//       intrinsics_std, distortion_std, rms_px          # optional
// Also read: a single-camera file as OpenCV's calibration sample writes it (camera_matrix,
// distortion_coefficients with 4, 5, 8, 12 or 14 entries of which those beyond k3 must be 0,
// image_width, image_height, optional fisheye_model and avg_reprojection_error; other keys
// ignored): one camera "cam0" at the world origin. OpenCV's reader keeps no line numbers, so these
// errors name the field with line 0.
#pragma once

#include <string>
#include <string_view>

#include "calib/rig.h"

namespace hanimcap::calib {

enum class RigFormat { kHanimcap, kKalibr, kOpenCv };
const char* RigFormatName(RigFormat format);  // "hanimcap" | "kalibr" | "opencv"
bool ParseRigFormat(std::string_view name, RigFormat* format);

// Throws std::invalid_argument for a rig Kalibr cannot hold: a pinhole-radtan camera with k3 != 0
// (Kalibr's radtan has no k3; dropping it would move pixels), and util::FormatError for one that
// would not read back (as RigToYaml).
std::string RigToKalibr(const Rig& rig);
Rig ParseKalibrCamchain(const std::string& yaml, const std::string& source_name = "<camchain>");

std::string RigToOpenCv(const Rig& rig);
Rig ParseOpenCvRig(const std::string& text, const std::string& source_name = "<opencv>");

// Which format a rig file's text is in: OpenCV by its "%YAML:1.0" directive, hanimcap by
// `format: hanimcap-rig`, Kalibr by a top-level `cam0`. Throws util::FormatError for none of them.
RigFormat DetectRigFormat(const std::string& text, const std::string& source_name);

// Any of the three formats, detected by content; `format` (optional) receives which one it was.
Rig ImportRig(const std::string& path, RigFormat* format = nullptr);
Rig ParseRigText(const std::string& text, const std::string& source_name, RigFormat* format = nullptr);

std::string ExportRig(const Rig& rig, RigFormat format);
// Replaces `path` only by a complete new file.
void WriteRigAs(const Rig& rig, RigFormat format, const std::string& path);

}  // namespace hanimcap::calib
