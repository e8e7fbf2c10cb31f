// hanimcap's own motion file: JSON, lossless (doubles round-trip exactly), one frame per line.
//
//   {"format":"hanimcap-motion","version":1,"loa":1,"table":"corrected","fps":30.0,
//   "joints":["HumanoidRoot","sacroiliac",...],          <- H-Anim 1.1 names, skeleton order
//   "frames":[
//   {"t_ns":0,"root_translation":[x,y,z],"rotations":[[w,x,y,z],...]},
//   ...
//   ]}
//
// "table" is "corrected" or "annex"; "joints" must be exactly the joints of Skeleton::Build(loa,
// table); each frame has one unit quaternion per joint (local, H-Anim semantics, see pose.h), the
// root translation in metres, and a timestamp in nanoseconds, strictly increasing. Unknown keys
// are errors.
#pragma once

#include <istream>
#include <ostream>
#include <string>

#include "hanim/motion.h"

namespace hanimcap::hanim {

void WriteMotionJson(std::ostream& out, const Motion& motion);

// Throws FormatError naming the line on malformed JSON or content that does not fit the format
// (unknown LOA, wrong joint list, wrong counts, non-unit quaternions, times out of order).
Motion ReadMotionJson(std::istream& in, const std::string& source_name);

}  // namespace hanimcap::hanim
