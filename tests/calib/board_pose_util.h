// Board poses for calibration tests built from exact projections (rig calibration, the mrcal peer).
#pragma once

#include <Eigen/Geometry>

#include "calib/board.h"

namespace hanimcap::board_test {

// T_world_board with the board's centre at `centre` and its face (+z) towards `facing`, turned by
// `spin` about its normal.
inline Eigen::Isometry3d FacingPose(const calib::Board& board, const Eigen::Vector3d& centre,
                                    const Eigen::Vector3d& facing, double spin) {
  const Eigen::Vector3d z = facing.normalized();
  const Eigen::Vector3d x0 = z.cross(Eigen::Vector3d::UnitY()).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(2) = z;
  T.linear().col(0) = Eigen::AngleAxisd(spin, z) * x0;
  T.linear().col(1) = z.cross(T.linear().col(0));
  const Eigen::Vector2d extent = calib::BoardExtent(board);
  T.translation() = centre - T.linear() * Eigen::Vector3d(extent.x() / 2, extent.y() / 2, 0);
  return T;
}

}  // namespace hanimcap::board_test
