// The OpenCV peer of `hanimcap bench calib`: a rendered chessboard session (synth/chessboard_render.h)
// calibrated as an OpenCV user would, with cv::findChessboardCorners and cv::cornerSubPix,
// cv::calibrateCamera (or cv::fisheye::calibrate) per camera and cv::stereoCalibrate chained from
// camera 0.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "bench/calibration_peer.h"
#include "calib/camera.h"
#include "synth/chessboard_render.h"

namespace hanimcap::bench {

struct OpenCvChessboardOptions {
  // Views per camera handed to calibrateCamera (it slows down badly with hundreds), and per pair
  // to stereoCalibrate: evenly spaced over the camera's (the pair's) detections in time order.
  int max_views = 60;
  int min_views = 4;         // a camera with fewer detections is left out
  int min_shared_views = 3;  // a pair with fewer frames seen together links no cameras
};

// Calibrates every camera of the session at `session_dir` from its frames of `chessboard`:
// intrinsics of `model` (pinhole-radtan: calibrateCamera, k1 k2 p1 p2, k3 held at 0;
// fisheye-equidistant: fisheye::calibrate with CALIB_CHECK_COND, the views it calls
// ill-conditioned dropped one by one and the rest tried again), then each camera's pose by
// stereoCalibrate (intrinsics fixed) along a spanning tree from camera 0 over the pairs with the
// most frames seen together (the same seq, host timestamps within half a frame). The world is
// camera 0's frame; cameras without a chain to it are left out (named in rig.description).
// Undecodable frames are skipped. `progress(done, total)` is called per frame read. `error` is set
// (and the rig empty) when camera 0 cannot be calibrated. Throws std::invalid_argument for a
// chessboard whose corner order a half turn makes ambiguous (squares_x + squares_y even), and
// capture::SessionError for a session that cannot be read.
PeerCalibration CalibrateChessboardWithOpenCv(const std::string& session_dir, const synth::Chessboard& chessboard,
                                              calib::CameraModel model,
                                              const std::function<void(int, int)>& progress = {},
                                              const OpenCvChessboardOptions& options = {});

// The inner corners of `chessboard` in `gray`, in the board's order (synth::Chessboard: row by row
// along the board's x, from the bottom-left black square): cv::findChessboardCorners refined by
// cv::cornerSubPix (on our renders 3-7 times nearer the truth than cv::findChessboardCornersSB at
// its worst corner), whose order may be any of the board's symmetries, put in that order by the
// handedness of the grid in the image (the printed face is seen from the front) and the colour of
// its first square. False when the board is not found whole.
bool FindChessboard(const cv::Mat& gray, const synth::Chessboard& chessboard, std::vector<cv::Point2f>* corners);

}  // namespace hanimcap::bench
