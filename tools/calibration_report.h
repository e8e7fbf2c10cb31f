// The report of `hanimcap calibrate` for a person to judge a calibration by: DIR/index.html, one
// page (styles and charts inline, SVG) that links the coverage map of each camera,
// DIR/<camera>_coverage.png, by a relative path, so that the folder can be moved or sent as a whole.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calib/board.h"
#include "calib/intrinsics.h"
#include "calib/rig_calibration.h"

namespace hanimcap {

struct CalibrationReport {
  std::string session;  // the session folder, as given
  std::string board_file;
  calib::Board board;
  std::string rig_file;  // where the rig was written
  std::string world;     // "floor" or a camera's name (RigCalibrationOptions::world)
  // Per session camera, in its order: the intrinsic calibration, nullopt when it failed (then the
  // command fails and writes no report, but a caller may).
  std::vector<std::string> camera_names;
  std::vector<int> board_views;  // per camera: frames in which the board was seen (>= 4 tags)
  std::vector<std::optional<calib::IntrinsicsResult>> intrinsics;
  calib::RigCalibrationResult rig;
  // The bundle adjustment refined the intrinsics too: the rig's cameras hold them as written,
  // which the rig section lists beside the per-camera calibration above.
  bool intrinsics_refined = false;
  std::vector<std::string> warnings;  // shown at the top: cameras left out, dropped views
};

// Writes DIR/index.html and the coverage maps, creating DIR. Throws std::runtime_error naming the
// file that cannot be written.
void WriteCalibrationReport(const CalibrationReport& report, const std::string& dir);

}  // namespace hanimcap
