#include "synth/tag_pattern.h"

#include <cmath>
#include <memory>
#include <stdexcept>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
}

#include "capture/apriltag_family.h"

namespace hanimcap::synth {
bool IsSupportedFamily(const std::string& family) { return capture::IsApriltagFamily(family); }

void TagPattern::CellAt(double x, double y, int* column, int* row) const {
  const double half_image = 0.5 * image_cells * cell_size;
  *column = static_cast<int>(std::floor((x + half_image) / cell_size));
  *row = static_cast<int>(std::floor((half_image - y) / cell_size));
}

TagPattern MakeTagPattern(const std::string& family, int id, double size, const TagPrintOptions& options) {
  const std::string what = "tag " + family + " " + std::to_string(id);
  if (!capture::IsApriltagFamily(family)) {
    throw std::invalid_argument(what + ": unknown family (the renderer knows " + capture::ApriltagFamilyNames() + ")");
  }
  if (!(size > 0) || !std::isfinite(size)) throw std::invalid_argument(what + ": size must be positive");
  if (!(options.margin_cells >= 0) || !std::isfinite(options.margin_cells)) {
    throw std::invalid_argument(what + ": the print margin must be zero or more cells");
  }
  // apriltag_to_image only reads the family, though its signature says otherwise.
  apriltag_family_t* fam = const_cast<apriltag_family_t*>(&capture::SharedApriltagFamily(family));
  if (id < 0 || static_cast<uint32_t>(id) >= fam->ncodes) {
    throw std::invalid_argument(what + ": the family has ids 0-" + std::to_string(fam->ncodes - 1));
  }
  std::unique_ptr<image_u8_t, void (*)(image_u8_t*)> image(apriltag_to_image(fam, id), image_u8_destroy);

  TagPattern p;
  p.family = family;
  p.id = id;
  p.image_cells = image->width;
  p.cell_size = size / fam->width_at_border;
  p.half_extent = (0.5 * image->width + options.margin_cells) * p.cell_size;
  p.white.resize(static_cast<size_t>(image->width) * image->width);
  for (int r = 0; r < image->height; ++r) {
    for (int c = 0; c < image->width; ++c)
      p.white[static_cast<size_t>(r) * image->width + c] = image->buf[r * image->stride + c] > 127;
  }
  return p;
}

}  // namespace hanimcap::synth
