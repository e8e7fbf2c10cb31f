// mrcal (Debian's mrcal 2.2 and python3-mrcal) as the reference peer of `hanimcap bench calib`:
// it calibrates the rig from our own AprilGrid corners, so that the comparison is of the solvers
// alone, not of the detectors.
#pragma once

#include <string>
#include <vector>

#include "bench/calibration_peer.h"
#include "calib/board.h"
#include "calib/board_view.h"
#include "calib/camera.h"

namespace hanimcap::bench {

// mrcal's calibration object is a regular grid of width_n x height_n points `spacing` apart
// (point (i, j) at (i spacing, j spacing, 0)); an AprilGrid's corners are not. They all lie on the
// grid of pitch gcd(tag_size, spacing * tag_size), though: with spacing p/q, corner column k is at
// (floor(k / 2) (p + q) + (k % 2) q) tag_size / q. So the board is given to mrcal as that grid,
// its points that are not tag corners marked missing in every view: mrcal then fits the board's
// exact geometry with one pose per instant, as our own calibration does. The cost is the missing
// points, which mrcal 2.2 still carries through its solve (40x the corners for spacing 0.3).
struct MrcalGrid {
  int width_n = 0;
  int height_n = 0;
  double spacing = 0;  // metres: tag_size / divisions
  int divisions = 0;   // q: grid steps per tag edge
  int tag_steps = 0;   // p + q: grid steps from one tag to the next
};

// Throws std::invalid_argument when the board's spacing is not p/q with q <= 20 (to 1e-9): the
// grid would be too fine for mrcal to carry.
MrcalGrid MrcalGridFor(const calib::Board& board);

// Calibrates `cameras` (intrinsics with `model`, and the rig) from `views` with mrcal's solver, run
// as `/usr/bin/python3` on a script of ours in `work_dir` (created if needed; its input, mrcal's
// .cameramodel files and log are left there). Views of different cameras with the same seq are the
// same instant; views of fewer than 4 corners are left out. cameras[c].fx() seeds camera c's focal
// length (mrcal needs only a rough value; 5-10 % off converged to the same optimum). Each corner is
// weighted by 1 / sigma, sigma^2 = trace(cov) / 2: mrcal takes isotropic weights only. Lens model
// LENSMODEL_OPENCV4 (k1 k2 p1 p2; our k3 is 0). Cameras without views are left out of the result;
// the world is the frame of the first camera with views (mrcal's reference). Returns `error` set,
// instead of throwing, when mrcal is not installed, has no such lens model (fisheye-equidistant:
// mrcal 2.2 has none) or fails (its message). Throws std::invalid_argument for views that are not
// of `board` or that name no camera, and for a board MrcalGridFor refuses. Takes ~20 s and 1.7 GB
// for 160 views of the A3 board (mrcal carries the grid's unseen points, see MrcalGrid).
PeerCalibration CalibrateWithMrcal(const calib::Board& board, const std::vector<calib::BoardView>& views,
                                   const std::vector<calib::Camera>& cameras, calib::CameraModel model,
                                   const std::string& work_dir);

}  // namespace hanimcap::bench
