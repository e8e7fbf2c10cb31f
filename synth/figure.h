// The subject as the renderer draws it: the body with its proportions, the tags as mounted on
// it, each tag's printed pattern, and the body's surface fitted under the tags.
#pragma once

#include <vector>

#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/subject.h"
#include "synth/body_surface.h"
#include "synth/tag_pattern.h"

namespace hanimcap::synth {

struct Figure {
  // The subject as rendered: the given one, except that a tag its marker set puts inside its own
  // segment's surface sits on the surface instead (its standoff grows by `lifts`). This is the
  // subject the truth stores.
  hanim::Subject subject;
  hanim::Body body;
  std::vector<hanim::PlacedTag> tags;  // in the order of subject.markers.tags
  std::vector<TagPattern> patterns;    // one per tag
  std::vector<Solid> solids;
  std::vector<double> lifts;  // per tag, metres; 0 for a tag that was on the surface
};

// Throws std::invalid_argument for a subject whose body or tags cannot be built (naming the tag).
Figure MakeFigure(const hanim::Subject& subject, const TagPrintOptions& print = {},
                  const BodySurfaceOptions& surface = {});

}  // namespace hanimcap::synth
