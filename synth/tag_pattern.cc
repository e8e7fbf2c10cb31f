#include "synth/tag_pattern.h"

#include <cmath>
#include <memory>
#include <stdexcept>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>
}

namespace synth {
namespace {

struct FamilyFunctions {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const FamilyFunctions kFamilies[] = {
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
};

const FamilyFunctions* FindFamily(const std::string& name) {
  for (const FamilyFunctions& f : kFamilies) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

}  // namespace

bool IsSupportedFamily(const std::string& family) { return FindFamily(family) != nullptr; }

void TagPattern::CellAt(double x, double y, int* column, int* row) const {
  const double half_image = 0.5 * image_cells * cell_size;
  *column = static_cast<int>(std::floor((x + half_image) / cell_size));
  *row = static_cast<int>(std::floor((half_image - y) / cell_size));
}

TagPattern MakeTagPattern(const std::string& family, int id, double size, const TagPrintOptions& options) {
  const std::string what = "tag " + family + " " + std::to_string(id);
  const FamilyFunctions* f = FindFamily(family);
  if (f == nullptr) {
    std::string known;
    for (const FamilyFunctions& k : kFamilies) known += std::string(known.empty() ? "" : ", ") + k.name;
    throw std::invalid_argument(what + ": unknown family (the renderer knows " + known + ")");
  }
  if (!(size > 0) || !std::isfinite(size)) throw std::invalid_argument(what + ": size must be positive");
  if (!(options.margin_cells >= 0) || !std::isfinite(options.margin_cells)) {
    throw std::invalid_argument(what + ": the print margin must be zero or more cells");
  }
  std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> fam(f->create(), f->destroy);
  if (id < 0 || static_cast<uint32_t>(id) >= fam->ncodes) {
    throw std::invalid_argument(what + ": the family has ids 0-" + std::to_string(fam->ncodes - 1));
  }
  std::unique_ptr<image_u8_t, void (*)(image_u8_t*)> image(apriltag_to_image(fam.get(), id), image_u8_destroy);

  TagPattern p;
  p.family = family;
  p.id = id;
  p.image_cells = image->width;
  p.cell_size = size / fam->width_at_border;
  p.half_extent = (0.5 * image->width + options.margin_cells) * p.cell_size;
  p.white.resize(static_cast<size_t>(image->width) * image->width);
  for (int r = 0; r < image->height; ++r) {
    for (int c = 0; c < image->width; ++c) p.white[static_cast<size_t>(r) * image->width + c] = image->buf[r * image->stride + c] > 127;
  }
  return p;
}

}  // namespace synth
