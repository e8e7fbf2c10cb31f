// Consistency checks of the annex tables, which find its errata: left/right mirror mismatches,
// sites on the wrong side of the body, distal finger joints above proximal ones.
#pragma once

#include <string>
#include <vector>

#include "hanim/annex.h"

namespace hanimcap::hanim {

struct ValidationIssue {
  enum class Kind { kMirrorMismatch, kWrongSide, kFingerOrder };
  Kind kind = Kind::kMirrorMismatch;
  int loa = 0;
  std::vector<std::string> names;  // the entries involved (the pair, the site, the two joints)
  double magnitude = 0;            // metres: the mismatch, the distance past the midline, the rise
  std::string message;
};

struct ValidationOptions {
  double mirror_tolerance = 0.02;   // metres between an offset and its mirrored twin
  double midline_tolerance = 0.02;  // metres from the body's midline for a midline site
};

// Checks every LOA table of the given variant. Mirror checks compare local offsets (a joint from
// its parent, a site from its segment's joint, both at LOA 3 except for LOA 1's own tips), so the
// annex's slightly asymmetric stance (the left leg stands 3 cm wider) is not taken for an error.
std::vector<ValidationIssue> ValidateTables(Table table, const ValidationOptions& options = {});

const char* IssueKindName(ValidationIssue::Kind kind);

}  // namespace hanimcap::hanim
