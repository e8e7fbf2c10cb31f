// The printed face of an AprilTag as the renderer draws it: the family's own image (from
// apriltag 3.3's apriltag_to_image, its white border included) with an extra white margin around
// it, as a grid of cells in the tag frame of hanim/markers.h (+x right, +y up as printed; the
// black square's edge is the tag's size).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hanimcap::synth {

struct TagPrintOptions {
  // White paper around the family's pattern, in cells beyond the family's own white border
  // (tag36h11: the printed square is 10 + 2 * margin cells across, the black square 8).
  double margin_cells = 1.0;
};

struct TagPattern {
  std::string family;
  int id = 0;
  int image_cells = 0;         // the family image's cells per side (tag36h11: 10)
  double cell_size = 0;        // metres: the tag's size / the black square's cells (tag36h11: 8)
  double half_extent = 0;      // metres from the centre to the printed edge, margin included
  std::vector<uint8_t> white;  // image_cells^2, row 0 at the top as printed: 1 white, 0 black

  // The cell under tag-frame point (x, y) in metres, as column and row of the family image
  // (outside it, in the margin, they run beyond 0 .. image_cells - 1); and whether it is white.
  void CellAt(double x, double y, int* column, int* row) const;
  bool IsWhite(int column, int row) const {
    if (column < 0 || row < 0 || column >= image_cells || row >= image_cells) return true;
    return white[static_cast<size_t>(row) * image_cells + column] != 0;
  }
};

// Families with square tags that apriltag 3.3 ships: tag16h5, tag25h9, tag36h10, tag36h11,
// tagStandard41h12, tagStandard52h13.
bool IsSupportedFamily(const std::string& family);

// Throws std::invalid_argument naming the family and id for an unknown family or an id the family
// lacks, or a size or margin that is not positive / non-negative.
TagPattern MakeTagPattern(const std::string& family, int id, double size, const TagPrintOptions& options = {});

}  // namespace hanimcap::synth
