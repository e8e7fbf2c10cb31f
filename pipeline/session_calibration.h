// The whole calibration of a recorded session, as `hanimcap calibrate` runs it and `hanimcap bench
// calib` measures it: the board's tags detected in every frame, each camera's intrinsics from its
// views of the board (calib/intrinsics.h; fisheye lenses twice, the second time from the board
// detected again with each camera's lens: session_calibration.cc says why), then the cameras'
// poses by one bundle adjustment over the views several cameras share (calib/rig_calibration.h),
// in the world of the board lying on the floor during the session's last seconds, or of one camera.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "calib/board.h"
#include "calib/board_view.h"
#include "calib/intrinsics.h"
#include "calib/rig.h"
#include "calib/rig_calibration.h"
#include "capture/detect_pipeline.h"
#include "pipeline/observer.h"

namespace hanimcap::pipeline {

struct SessionCalibrationOptions {
  calib::IntrinsicsOptions intrinsics;  // the camera model, k3
  std::string world = "floor";          // "floor" or a camera's name
  double floor_seconds = 1;             // the board lies on the floor for the session's last seconds
  // Also refine the intrinsics in the bundle adjustment. On by default: there the views of all
  // cameras constrain each board pose, which pins the principal point and the distortion better than
  // one camera's views do (docs/BENCHMARKS.md, "Calibration").
  bool refine_intrinsics = true;
  Observer observer;  // progress, and a line per stage ("calibrate: ...")

  // Throws std::invalid_argument naming the field for a floor_seconds that is not positive, an empty
  // world, or intrinsics options that do not check.
  void Check() const;
};

// The board views of a session (the last detection's, when there are two), their t_ns moved onto
// one clock for all cameras (capture/clock_alignment.h).
struct BoardDetection {
  std::vector<calib::BoardView> views;  // all cameras, in the session's order
  std::vector<int> views_per_camera;    // frames in which the board was seen (>= 4 tags)
  std::vector<int64_t> last_t_ns;       // per camera, of its last frame (decoded or not)
  std::vector<bool> any_frame;
  std::vector<int64_t> clock_shift_ns;  // per camera, added to its device timestamps
  capture::DetectPipelineStats stats;
  double seconds = 0;  // wall time of the detection (both passes, if two)
};

// What the calibration found: everything the report (report/calibration_report.h) and the command's
// summary show.
struct SessionCalibration {
  std::string session;  // the session folder, as given
  std::string board_file;
  calib::Board board;
  std::string world;                      // "floor" or a camera's name (RigCalibrationOptions::world)
  std::vector<std::string> camera_names;  // the session's cameras, in its order
  BoardDetection detection;
  // Per session camera: the intrinsic calibration. CalibrateSession fails when one cannot be made; a
  // caller that assembles a calibration of its own may leave one out (nullopt).
  std::vector<std::optional<calib::IntrinsicsResult>> intrinsics;
  calib::RigCalibrationResult rig_calibration;
  // The bundle adjustment refined the intrinsics too: the rig's cameras hold them as written, which
  // the report lists beside the per-camera calibration.
  bool intrinsics_refined = false;
  std::vector<std::string> warnings;  // cameras left out, dropped views
  calib::Rig rig;                     // the calibrated cameras (those in the rig), with their std devs
  double seconds = 0;                 // wall time of the whole calibration, detection included
};

// Throws OptionError (pipeline/option_error.h) for a world that is neither "floor" nor a camera of
// the session, std::invalid_argument for options that do not check, and std::runtime_error saying
// what to record or change when the board file is unusable, a camera's intrinsics cannot be
// calibrated (every such camera named) or the rig cannot be; a camera that shares no view with the
// others is left out of `rig`, with a warning.
SessionCalibration CalibrateSession(const std::string& session, const std::string& board_file,
                                    const SessionCalibrationOptions& options);

}  // namespace hanimcap::pipeline
