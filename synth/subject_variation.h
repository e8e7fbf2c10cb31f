// A synthetic subject drawn from a seed: body height, per-segment proportions, and how far each
// tag ended up from where the marker set says (nobody sticks a tag exactly on the spot). The
// drawn subject is the truth a session is rendered from and stores.
#pragma once

#include <cstdint>

#include "hanim/annex.h"
#include "hanim/markers.h"
#include "hanim/subject.h"

namespace hanimcap::synth {

// All Gaussian; sizes are clipped at 2.5 sigma so that no draw gives an implausible body.
struct SubjectVariationOptions {
  double height_sigma = 0.05;           // relative: every segment is scaled by one body factor N(1, this)
  double segment_sigma = 0.03;          // relative, per left/right pair of segments (and each midline one), on top
  double asymmetry_sigma = 0.005;       // relative, per segment: left and right differ by this much
  double mount_position_sigma = 0.005;  // metres, along each axis of the skin (the tag's plane)
  double mount_tilt_sigma = 0.05;       // radians (about 3 deg), the normal tipped about each in-plane axis
  double mount_rotation_sigma = 0.05;   // radians, about the normal
  double mount_standoff_sigma = 0.001;  // metres, on the standoff (kept at 0.5 mm or more)
};

// The subject's body at `loa` with drawn scales and `nominal`'s tags moved by drawn mounting
// errors. Uses the streams Stream::kSubject and Stream::kMounts of `seed`.
hanim::Subject DrawSubject(const hanim::MarkerSet& nominal, int loa, hanim::Table table, uint64_t seed,
                           const SubjectVariationOptions& options = {});

// The default body (every scale 1) wearing `markers` exactly as specified.
hanim::Subject NominalSubject(const hanim::MarkerSet& markers, int loa, hanim::Table table);

}  // namespace hanimcap::synth
