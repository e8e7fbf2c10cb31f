// An AprilGrid calibration board (Kalibr's layout: a grid of AprilTags with a gap between them) and
// its file, board.yaml.
//
// Board frame: x right and y up as printed, z out of the printed face; the origin is the outer
// (bottom-left) corner of the first tag's black square; ids increase along x, then along y. Tag
// (row r, col c) has id first_id + r * cols + c, and its black square spans
// [c (1 + spacing) size, c (1 + spacing) size + size] in x (Kalibr's corner x =
// floor(k / 2) (1 + spacing) size + (k % 2) size for corner column k), and likewise in y.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "util/format_error.h"

namespace hanimcap::calib {

struct Board {
  std::string family = "tag36h11";  // tag36h11 or tagStandard41h12 (the families hanimcap detects)
  int rows = 0;
  int cols = 0;
  double tag_size = 0;   // metres: the edge of a tag's black square (apriltag's "tag size")
  double spacing = 0.3;  // the gap between two tags / tag_size (Kalibr's tagSpacing)
  int first_id = 0;
  // 1: apriltag's standard image (a 1-cell black border), which apriltag 3.3 decodes. 2: Kalibr's
  // printout (a 2-cell black border in the same black square), which apriltag 3.3 does not decode;
  // a board read from a Kalibr file has 2. See CheckDecodable.
  int border_bits = 1;
  // The paper the board is laid out for (a4, a3, a2, a1, a0, letter), or empty: the smallest A
  // size it fits on. A board is printed at true scale only, never scaled to another paper.
  std::string paper;

  bool operator==(const Board&) const = default;
};

int NumTags(const Board& board);  // rows * cols
bool HasTag(const Board& board, int id);
// Row and column of a tag, counted from the origin (row 0 at the bottom as printed). Throws
// std::out_of_range for an id that is not on the board.
void TagPosition(const Board& board, int id, int* row, int* col);
// The four corners of a tag's black square in the board frame (z = 0), in apriltag's order:
// p0 bottom-left as printed, p1 bottom-right, p2 top-right, p3 top-left (tag-frame (-1, -1),
// (1, -1), (1, 1), (-1, 1) times size / 2 around the tag's centre). Throws std::out_of_range.
std::array<Eigen::Vector3d, 4> TagCorners(const Board& board, int id);
// Width (x) and height (y) of the grid of black squares, metres, from the origin.
Eigen::Vector2d BoardExtent(const Board& board);

// Throws std::invalid_argument explaining why, for a board whose tags apriltag 3.3 cannot decode
// (border_bits 2, Kalibr's printout). Printing and calibration call it.
void CheckDecodable(const Board& board);

// Paper sizes in mm, portrait (width < height). False for an unknown name.
bool PaperSize(std::string_view name, double* width_mm, double* height_mm);

// board.yaml, the project's keys:
//   format: hanimcap-board
//   version: 1
//   family: tag36h11      # optional, tag36h11 by default
//   rows: 5               # tags along y
//   cols: 4               # tags along x
//   tag_size_m: 0.038     # edge of the black square, metres
//   spacing: 0.3          # gap / tag_size
//   first_id: 300         # optional, 0 by default
//   border_bits: 1        # optional, 1 by default
//   paper: a4             # optional
// or Kalibr's aprilgrid.yaml (read only; family tag36h11, border_bits 2):
//   target_type: aprilgrid
//   tagCols: 6
//   tagRows: 6
//   tagSize: 0.088
//   tagSpacing: 0.3
//   codeOffset: 0         # optional: the first id
// Unknown keys are errors. The spacing must keep the tags' standard images (the black square and
// the family's white border, 1 cell for tag36h11) from overlapping: at least 0.25 for tag36h11.
// Throws util::FormatError naming the source, the line and the field.
Board ReadBoard(const std::string& path);
Board ParseBoard(const std::string& yaml, const std::string& source_name = "<board>");

// The project's format; numbers in the shortest form that reads back to the same double, so a
// write/read round trip is exact. Throws util::FormatError for a board that would not read back.
std::string BoardToYaml(const Board& board);
void WriteBoard(const Board& board, const std::string& path);

}  // namespace hanimcap::calib
