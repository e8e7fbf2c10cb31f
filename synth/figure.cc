#include "synth/figure.h"

namespace synth {

Figure MakeFigure(const hanim::Subject& subject, const TagPrintOptions& print, const BodySurfaceOptions& surface) {
  Figure f{subject, hanim::MakeBody(subject), {}, {}, {}};
  f.tags = hanim::PlaceTags(f.body, subject.markers);
  std::vector<TagFootprint> footprints;
  for (size_t i = 0; i < f.tags.size(); ++i) {
    const hanim::TagMount& m = subject.markers.tags[i];
    f.patterns.push_back(MakeTagPattern(m.family, m.id, f.tags[i].size, print));
    footprints.push_back({f.tags[i].joint, f.tags[i].T_rest_tag, f.patterns.back().half_extent});
  }
  f.solids = MakeBodySurface(f.body, footprints, surface);
  return f;
}

}  // namespace synth
