// hanimcap bench calib: our calibration against the truth of a rendered calibration session, and
// beside it what a user could calibrate with instead, from sessions rendered under the same board
// poses: OpenCV's calibrateCamera (and stereoCalibrate for the poses) on a chessboard, and mrcal
// on our AprilGrid corners (the reference of the field).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bench/calibration_peer.h"
#include "calib/camera.h"
#include "calib/rig_eval.h"
#include "pipeline/board_session.h"
#include "pipeline/observer.h"

namespace hanimcap::bench {

// "hanimcap", "opencv-chessboard", "mrcal".
const std::vector<std::string>& CalibMethodNames();

struct CalibBenchOptions {
  std::string rig_file = "calib/rigs/studio4.yaml";  // the true rig (3 cameras or more)
  std::string board_file = "calib/boards/a2.yaml";
  // The sessions are rendered into work_dir/aprilgrid and work_dir/chessboard (replacing earlier
  // ones), mrcal's files go to work_dir/mrcal.
  std::string work_dir = "out/bench/calib";
  // The benchmark's scenario: 40 views per camera, noise 2 DN, MJPEG q90; one frame per held pose
  // (the sessions are the frames a recorder keeps; rendering every frame of the carried board would take
  // 30 times as long and add only views that calibration's view selection drops).
  pipeline::BoardSessionSettings session = [] {
    pipeline::BoardSessionSettings s;
    s.views_per_camera = 40;
    s.noise = 2;
    s.jpeg_quality = 90;
    s.held_only = true;
    return s;
  }();
  calib::CameraModel model = calib::CameraModel::kPinholeRadtan;
  std::vector<std::string> methods = CalibMethodNames();
  pipeline::Observer observer;  // progress, and a line per stage ("bench calib: ...")
};

struct CalibBenchResult {
  PeerCalibration calibration;  // error set when the method did not run
  // Against the truth after a rigid alignment on the camera centres (each method calibrates in a
  // world of its own); for a rig of fewer than 3 cameras, after moving the estimate's first camera
  // onto the true one.
  std::optional<calib::RigEvaluation> aligned;
  // hanimcap only: in the world it calibrated from the board on the floor, without alignment
  // (floor_tilt_deg, heading_err_deg and the cameras' poses in the floor's world).
  std::optional<calib::RigEvaluation> floor;
};

// Renders both sessions (same seed, same board motion), calibrates with each method and scores it.
// Throws std::runtime_error for a rig or board that cannot be rendered or for hanimcap's own
// calibration failing; a peer that fails is reported in its result.
std::vector<CalibBenchResult> RunCalibBench(const CalibBenchOptions& options);

// JSON lines, no trailing newline on each: per method and camera {"bench":"calib","method":...,
// "camera":...,"focal_rel_err":...,"principal_point_err_px":...,"position_err_mm":...,
// "rotation_err_deg":...,"projection_err_px":...,"projection_rms_px":...,"rms_px":...,"views":N};
// then per method a summary {"bench":"calib","method":...,"summary":true,"cameras":N,"max_...":...,
// "seconds":...} with, for hanimcap, "floor_tilt_deg", "heading_err_deg", "floor_position_err_mm"
// and "floor_rotation_err_deg"; a method that did not run: {"bench":"calib","method":...,"error":...}.
std::vector<std::string> CalibResultJson(const CalibBenchResult& result);
// The same figures as a table for people.
std::string CalibResultTable(const std::vector<CalibBenchResult>& results);

}  // namespace hanimcap::bench
