#include "synth/chessboard_render.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "synth/session_output.h"

namespace hanimcap::synth {
namespace {

using json = nlohmann::json;

void CheckChessboard(const Chessboard& b) {
  if (b.squares_x < 3 || b.squares_y < 3) {
    throw std::invalid_argument("a chessboard needs at least 3 squares along each side (it has " +
                                std::to_string(b.squares_x) + " x " + std::to_string(b.squares_y) + ")");
  }
  if (!(b.square_size_m > 0) || !std::isfinite(b.square_size_m)) {
    throw std::invalid_argument("a chessboard's square size must be positive");
  }
}

// The line of truth/chessboard_corners.jsonl (see RenderChessboardSession).
std::string CornersLine(const Chessboard& chessboard, const calib::RigCamera& camera, int seq, const FrameTiming& ft,
                        const Eigen::Isometry3d& T_world_board) {
  json line = {{"camera", camera.camera.name},
               {"seq", seq},
               {"t_true_ns", ft.t_true_ns},
               {"t_ns", ft.t_ns},
               {"dropped", ft.dropped}};
  json corners = json::array();
  // The printed face is seen when the camera centre lies on its +z side.
  const Eigen::Vector3d eye_board = T_world_board.inverse() * camera.T_world_cam.translation();
  const auto round7 = [](double v) { return std::round(v * 1e7) / 1e7; };
  for (int i = 0; eye_board.z() > 0 && i < NumInnerCorners(chessboard); ++i) {
    Eigen::Vector2d uv;
    if (!calib::ProjectWorldPoint(camera, T_world_board * ChessboardCorner(chessboard, i), &uv)) continue;
    if (!calib::IsInImage(camera.camera, uv)) continue;
    corners.push_back({{"id", i}, {"px", {round7(uv.x()), round7(uv.y())}}});
  }
  line["corners"] = corners;
  return line.dump();
}

}  // namespace

int NumInnerCorners(const Chessboard& chessboard) { return (chessboard.squares_x - 1) * (chessboard.squares_y - 1); }

Eigen::Vector3d ChessboardCorner(const Chessboard& chessboard, int index) {
  if (index < 0 || index >= NumInnerCorners(chessboard)) {
    throw std::out_of_range("chessboard corner " + std::to_string(index) + ": the board has corners 0-" +
                            std::to_string(NumInnerCorners(chessboard) - 1));
  }
  const int nx = chessboard.squares_x - 1;
  const double s = chessboard.square_size_m;
  return {chessboard.origin_m.x() + (index % nx + 1) * s, chessboard.origin_m.y() + (index / nx + 1) * s, 0};
}

Chessboard ChessboardLike(const calib::Board& board, double squares_per_pitch) {
  const Eigen::Vector2d extent = calib::BoardExtent(board);
  if (!(squares_per_pitch > 0)) throw std::invalid_argument("ChessboardLike: squares_per_pitch must be positive");
  const double pitch = (1 + board.spacing) * board.tag_size / squares_per_pitch;
  Chessboard best;
  double best_area = 0;
  for (const int sx :
       {static_cast<int>(std::floor(extent.x() / pitch)), static_cast<int>(std::ceil(extent.x() / pitch))}) {
    for (const int sy :
         {static_cast<int>(std::floor(extent.y() / pitch)), static_cast<int>(std::ceil(extent.y() / pitch))}) {
      if (sx < 3 || sy < 3 || (sx + sy) % 2 == 0) continue;
      const double s = std::min(extent.x() / sx, extent.y() / sy);
      const double area = s * s * sx * sy;
      if (area <= best_area) continue;
      best_area = area;
      best.squares_x = sx;
      best.squares_y = sy;
      best.square_size_m = s;
    }
  }
  if (best_area == 0) {
    throw std::invalid_argument("the board's grid (" + std::to_string(extent.x()) + " x " + std::to_string(extent.y()) +
                                " m) is too small for a chessboard of 3 x 4 squares at " +
                                std::to_string(squares_per_pitch) + " per tag pitch");
  }
  best.origin_m = 0.5 * (extent - best.square_size_m * Eigen::Vector2d(best.squares_x, best.squares_y));
  return best;
}

BoardPrint MakeChessboardPrint(const Chessboard& chessboard) {
  CheckChessboard(chessboard);
  const double s = chessboard.square_size_m;
  TagPattern square;
  square.family = "chessboard";
  square.image_cells = 1;
  square.cell_size = s;
  square.half_extent = s / 2;
  square.white = {0};
  BoardPrint print;
  print.square_size = s;
  for (int b = 0; b < chessboard.squares_y; ++b) {
    for (int a = (b % 2); a < chessboard.squares_x; a += 2) {
      print.patterns.push_back(square);
      print.tag_centres.push_back(
          Eigen::Vector3d(chessboard.origin_m.x() + (a + 0.5) * s, chessboard.origin_m.y() + (b + 0.5) * s, 0));
    }
  }
  print.card_min = chessboard.origin_m - Eigen::Vector2d(s, s);
  print.card_max = chessboard.origin_m + Eigen::Vector2d(chessboard.squares_x + 1, chessboard.squares_y + 1) * s;
  return print;
}

SessionRenderSummary RenderChessboardSession(const std::string& folder, const Chessboard& chessboard,
                                             const calib::Rig& rig, const BoardMotion& motion,
                                             const SessionRenderOptions& options) {
  const BoardPrint print = MakeChessboardPrint(chessboard);
  const json description = {
      {"format", "hanimcap-chessboard"},           {"version", 1},
      {"squares_x", chessboard.squares_x},         {"squares_y", chessboard.squares_y},
      {"square_size_m", chessboard.square_size_m}, {"origin_m", {chessboard.origin_m.x(), chessboard.origin_m.y()}}};
  BoardSessionTruth truth;
  truth.files = {{"truth/chessboard.json", description.dump(2) + "\n"}};
  truth.lines_path = "truth/chessboard_corners.jsonl";
  truth.line = [&chessboard](const calib::RigCamera& camera, int seq, const FrameTiming& timing,
                             const Eigen::Isometry3d& T_world_board, const CameraScene&,
                             const RayMap&) { return CornersLine(chessboard, camera, seq, timing, T_world_board); };
  return RenderPrintSession(folder, print, truth, rig, motion, options);
}

}  // namespace hanimcap::synth
