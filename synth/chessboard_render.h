// A rendered chessboard calibration session, the peer of an AprilGrid session (synth/board_render.h)
// for `hanimcap bench calib`: a chessboard as OpenCV's calibrateCamera takes it, carried through the
// same board motion, so that both calibrations see the board at the same poses.
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/board.h"
#include "calib/rig.h"
#include "synth/board_motion.h"
#include "synth/board_render.h"
#include "synth/session_render.h"

namespace hanimcap::synth {

// squares_x x squares_y squares, black and white in turn, on a white card with a quiet zone one
// square wide around them (the white OpenCV's detector needs beyond the outer squares).
//
// Board frame: x right, y up as printed, z out of the printed face, like an AprilGrid's
// (calib/board.h). The bottom-left square is black and its outer (bottom-left) corner lies at
// `origin_m`; square (a, b) (a along x, b along y, from 0) is black when a + b is even. Inner
// corner (i, j), i = 0 .. squares_x - 2 along x, j = 0 .. squares_y - 2 along y, lies at
// origin_m + ((i + 1), (j + 1)) * square_size_m, z = 0, and has index j * (squares_x - 1) + i.
struct Chessboard {
  int squares_x = 0;
  int squares_y = 0;
  double square_size_m = 0;
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();
};

int NumInnerCorners(const Chessboard& chessboard);  // (squares_x - 1) * (squares_y - 1)
// Inner corner `index` in the board frame (see Chessboard). Throws std::out_of_range.
Eigen::Vector3d ChessboardCorner(const Chessboard& chessboard, int index);

// A chessboard over the area of `board`'s grid of black squares (calib::BoardExtent), sharing its
// centre (so that one T_world_board puts both boards at the same place), with `squares_per_pitch`
// squares along each tag pitch ((1 + spacing) tag_size) or about that. The default, 2, gives as many
// inner corners per area as the AprilGrid has tag corners (4 per pitch^2), so that a comparison
// gives neither board fewer corners; 1 gives larger squares for small images. The square counts
// are the rounding down or up of the extent over the square pitch along each axis whose sum is odd
// (one even, one odd: OpenCV's advice, a board that no half turn maps onto itself, so its corner
// order has one reading), of these the one covering the most area; the squares are the largest
// that fit in the extent. Throws std::invalid_argument for a board too small for 3 x 4 squares.
Chessboard ChessboardLike(const calib::Board& board, double squares_per_pitch = 2);

// The chessboard's squares as a BoardPrint (each black square a one-cell pattern) and its card.
// Throws std::invalid_argument for fewer than 3 squares along an axis or a size that is not positive.
BoardPrint MakeChessboardPrint(const Chessboard& chessboard);

// Renders `motion` of `chessboard` seen by every camera of `rig` into a new session folder, exactly
// as RenderBoardSession renders an AprilGrid (one renderer, RenderPrintSession: the same frames,
// timing, room, noise and board pose per frame for the same motion, rig and options). Instead of
// board.yaml and truth/tags.jsonl it writes truth/chessboard.json (the board) and
// truth/chessboard_corners.jsonl, one line per camera and recorded frame:
//   {"camera": "cam0", "seq": 12, "t_true_ns": ..., "t_ns": ..., "dropped": false,
//    "corners": [{"id": 0, "px": [u, v]}, ...]}
// with every inner corner in view (the printed face towards the camera, the corner inside the
// image), its true pixel in OpenCV's convention to 1e-7 px. Throws like RenderBoardSession.
SessionRenderSummary RenderChessboardSession(const std::string& folder, const Chessboard& chessboard,
                                             const calib::Rig& rig, const BoardMotion& motion,
                                             const SessionRenderOptions& options);

}  // namespace hanimcap::synth
