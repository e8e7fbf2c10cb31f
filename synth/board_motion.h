// Where a calibration board is carried during a rendered calibration session (docs/SYNTH.md): held
// in front of each camera in turn (close and far, tilted, its corners taken to every part of the
// image), then where pairs of cameras both see it, and at last lying face up on the floor where as
// many cameras as possible see it. The board is held still at each pose for a moment and carried
// smoothly between poses, as a person does, so that motion blur stays small.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/board.h"
#include "calib/rig.h"

namespace hanimcap::synth {

struct BoardMotionOptions {
  int views_per_camera = 40;  // poses held in front of each camera
  int views_per_pair = 6;     // poses held where two cameras both see the board, per pair that can
  double max_tilt_deg = 60;   // about the board's x and y axes, away from facing the camera
  // How much of the image the board spans (its larger projected side / the image's smaller side)
  // in the closest and the farthest views of a camera.
  double near_fill = 0.75;
  double far_fill = 0.3;
  double margin_px = 6;  // the board's printed tags stay this far inside the image
  // Each pose is held still this long (4-5 frames at 30 fps); at a low frame rate make it at least
  // one frame period, so that every pose is in a frame.
  double hold_seconds = 0.15;
  double speed = 0.6;           // m/s: how fast the board's centre is carried between poses...
  double turn_speed_deg = 120;  // ...and turned, deg/s (peaks); a move takes the longer of both
  double min_move_seconds = 0.3;
  double floor_seconds = 1;  // lying still on the floor at the end
  // Lying there, a camera counts as seeing it when its tags are at least this large (their shortest
  // side, px): apriltag finds few smaller tags (docs/BENCHMARKS.md).
  double floor_min_tag_px = 10;
  uint64_t seed = 1;  // tilts, rolls, distances

  // Throws std::invalid_argument naming the field for views_per_camera below 1, negative
  // views_per_pair, a max_tilt_deg not in [0, 80), a fill outside (0, 1], a negative hold time, or a
  // speed or min_move_seconds that is not positive (the moves would never end).
  void Check() const;
};

struct BoardKey {
  enum class Purpose { kCamera, kPair, kFloor, kWaypoint };
  Purpose purpose = Purpose::kCamera;
  std::vector<int> cameras;  // the cameras the pose is for (rig indices); kFloor: those that see it
  Eigen::Isometry3d T_world_board = Eigen::Isometry3d::Identity();
  double start = 0, end = 0;  // s: held still from start to end (a waypoint is passed, end == start)
};

struct BoardMotion {
  std::vector<BoardKey> keys;                        // in time order
  double duration = 0;                               // s: the end of the last key
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // board frame: where it is carried by

  // The board's pose at time t (s, clamped to [0, duration]): a key's pose while it is held, eased
  // in and out between keys (the board's centre along a line, its rotation along the shortest arc).
  Eigen::Isometry3d PoseAt(double t) const;
  // The key held at time t, or -1 while the board is carried.
  int KeyAt(double t) const;
};

// Throws std::invalid_argument for options that fail Check(), a rig without cameras or a board
// without tags, and std::runtime_error naming the camera when it cannot be given any view.
BoardMotion PlanBoardMotion(const calib::Board& board, const calib::Rig& rig, const BoardMotionOptions& options = {});

// For TimingOptions::recorded: the last frame of each held pose at `fps`, as a recorder keeps when it
// saves a frame each time the board comes to rest. The floor's is the session's last frame, so that
// `calibrate --floor-seconds` (the last second) takes in the floor and nothing before it.
std::function<bool(int frame)> HeldFramesOnly(const BoardMotion& motion, double fps);

// Whether `camera` sees the whole printed grid (the tags' black squares and their white border) at
// least `margin_px` inside its image, the printed face towards it at under 80 degrees.
bool BoardInView(const calib::Board& board, const calib::RigCamera& camera, const Eigen::Isometry3d& T_world_board,
                 double margin_px);

// The centre of the board's grid of black squares, board frame.
Eigen::Vector3d BoardCentre(const calib::Board& board);

}  // namespace hanimcap::synth
