#include "synth/figure.h"

namespace hanimcap::synth {
namespace {

std::vector<TagFootprint> Footprints(const Figure& f) {
  std::vector<TagFootprint> out;
  for (size_t i = 0; i < f.tags.size(); ++i)
    out.push_back({f.tags[i].joint, f.tags[i].T_rest_tag, f.patterns[i].half_extent});
  return out;
}

}  // namespace

Figure MakeFigure(const hanim::Subject& subject, const TagPrintOptions& print, const BodySurfaceOptions& surface) {
  Figure f{subject, hanim::MakeBody(subject), {}, {}, {}, {}};
  f.tags = hanim::PlaceTags(f.body, f.subject.markers);
  for (size_t i = 0; i < f.tags.size(); ++i) {
    const hanim::TagMount& m = f.subject.markers.tags[i];
    f.patterns.push_back(MakeTagPattern(m.family, m.id, f.tags[i].size, print));
  }
  f.solids = MakeBodySurface(f.body, Footprints(f), surface);
  f.lifts = LiftTags(f.solids, Footprints(f), surface);
  bool lifted = false;
  for (size_t i = 0; i < f.lifts.size(); ++i) {
    if (f.lifts[i] > 0) {
      f.subject.markers.tags[i].standoff += f.lifts[i];
      lifted = true;
    }
  }
  if (lifted) f.tags = hanim::PlaceTags(f.body, f.subject.markers);
  return f;
}

}  // namespace hanimcap::synth
