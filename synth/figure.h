// The subject as the renderer draws it: the body with its proportions, the tags as mounted on
// it, each tag's printed pattern, and the body's surface fitted under the tags.
#pragma once

#include <vector>

#include "hanim/body.h"
#include "hanim/markers.h"
#include "hanim/subject.h"
#include "synth/body_surface.h"
#include "synth/tag_pattern.h"

namespace synth {

struct Figure {
  hanim::Subject subject;
  hanim::Body body;
  std::vector<hanim::PlacedTag> tags;  // in the order of subject.markers.tags
  std::vector<TagPattern> patterns;    // one per tag
  std::vector<Solid> solids;
};

// Throws std::invalid_argument for a subject whose body or tags cannot be built (naming the tag).
Figure MakeFigure(const hanim::Subject& subject, const TagPrintOptions& print = {},
                  const BodySurfaceOptions& surface = {});

}  // namespace synth
