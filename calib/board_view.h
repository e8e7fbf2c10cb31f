// One camera's view of the calibration board at one instant: which tag corners it saw, where, and
// where they are on the board. What intrinsic and rig calibration are computed from.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "calib/board.h"
#include "capture/tag_observation.h"

namespace hanimcap::calib {

struct BoardCorner {
  int tag_id = 0;
  int corner = 0;                                     // 0-3, apriltag's order (calib/board.h TagCorners)
  Eigen::Vector2d pixel;                              // OpenCV's convention
  Eigen::Vector3d board_point;                        // board frame, metres (z = 0)
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();  // px^2, from the detector
};

struct BoardView {
  int camera = 0;  // index into the session's cameras
  uint64_t seq = 0;
  int64_t t_ns = 0;
  std::vector<BoardCorner> corners;  // 4 per tag seen, sorted by (tag_id, corner)
  int num_tags() const { return static_cast<int>(corners.size() / 4); }
};

// The board's tags among one frame's detections (other ids, e.g. body tags, are ignored). nullopt
// when fewer than `min_tags` of the board's tags were seen: too few for a pose.
std::optional<BoardView> ExtractBoardView(const Board& board, const capture::FrameDetections& frame, int min_tags = 4);

}  // namespace hanimcap::calib
