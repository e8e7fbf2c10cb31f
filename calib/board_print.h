// A board as a printable page at true scale (SVG, PDF or PNG, through cairo): the tags drawn cell by
// cell from apriltag's own images, a line of the board's parameters, and a 10 cm ruler with mm
// ticks to check that the printer did not scale the page.
#pragma once

#include <string>

#include <Eigen/Core>

#include "calib/board.h"

namespace hanimcap::calib {

// Where everything goes on the page, in mm from the page's top-left corner (x right, y down).
struct BoardPage {
  std::string paper;  // a4, ...
  bool landscape = false;
  double width_mm = 0;
  double height_mm = 0;
  Eigen::Vector2d origin_mm = Eigen::Vector2d::Zero();  // the board frame's origin
  Eigen::Vector2d ruler_mm = Eigen::Vector2d::Zero();   // the ruler's 0 mark, on its baseline
  Eigen::Vector2d text_mm = Eigen::Vector2d::Zero();    // the first text line's baseline start
};

// The board on `paper` (empty: the board's own paper, else the smallest A size it fits), portrait
// or landscape as the grid is taller or wider, with at least 10 mm of white around the grid and
// room for the text and the ruler below it. Throws std::invalid_argument when it does not fit.
BoardPage LayOutBoard(const Board& board, const std::string& paper = "");

// A board-frame point (metres) on the page (mm, y down).
Eigen::Vector2d BoardToPage(const BoardPage& page, const Eigen::Vector3d& p_board);

struct BoardPrintOptions {
  std::string paper;  // as LayOutBoard, which checks it
  double dpi = 300;   // PNG only (written into the file's pHYs chunk so that it prints at true scale)

  // Check(): throws std::invalid_argument naming the field for a dpi outside 10-1200. PrintBoard
  // calls it first.
  void Check() const;
};

// Writes the page to `path`, as its extension says (.svg, .pdf, .png); the file is replaced only by
// a complete new one. Throws std::invalid_argument for options that fail Check(), a board that
// cannot be printed (see CheckDecodable, LayOutBoard) and an unknown extension, and
// std::runtime_error when writing fails.
void PrintBoard(const Board& board, const std::string& path, const BoardPrintOptions& options = {});

}  // namespace hanimcap::calib
