// What `hanimcap bench calib` gets from each calibration method it compares: the rig a method
// calibrated, in a frame of its own (scored after a rigid alignment to the truth), and its
// statistics.
#pragma once

#include <string>
#include <vector>

#include "calib/rig.h"

namespace hanimcap::bench {

struct PeerCalibration {
  std::string method;  // "hanimcap", "opencv-chessboard", "mrcal"
  // Cameras in the session's order, with their intrinsics and T_world_cam. The world is the
  // method's own (a camera's frame, or the floor for hanimcap). Cameras the method could not
  // calibrate are left out; `rig` may then hold fewer cameras than the session.
  calib::Rig rig;
  std::vector<double> rms_px;   // per camera in `rig`: RMS reprojection error of its corners
  std::vector<int> views_used;  // per camera in `rig`: board views the method used
  double seconds = 0;           // wall time of the method's calibration (its detection included)
  // Empty when the method ran; otherwise why it did not (a missing program, too few views), and
  // `rig` is empty. The bench prints it and goes on with the other methods.
  std::string error;
};

}  // namespace hanimcap::bench
