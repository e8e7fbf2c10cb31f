// The example rigs shipped in calib/rigs/*.yaml, built in code: the files are this code's output
// (tests/calib/example_rigs_test.cc checks that they match, and rewrites them when
// HANIMCAP_WRITE_EXAMPLE_RIGS=1 is set).
//   studio4: 4 cameras at the corners of a 3 x 3 m area (x, z = +-1.5 m), 2 m high, looking at (0, 1, 0)
//   desk2:   2 cameras 0.6 m apart on a desk 2.5 m in front of the subject (+Z), 1.2 m high,
//            converging on (0, 1, 0)
//   mono1:   1 camera at (0, 1.2, 3) looking at (0, 1, 0)
//   trio640: 3 cameras of 640x480 around the subject (the bundled recordings')
//   close4:  4 cameras 2 m from the centre, 1.3 m high (the detection benchmark's: tags of 17-40 px)
//   front3:  3 cameras in an arc in front of the subject, 2.2 m out, 2 m high (the bundled recordings')
// All 1280x720 with mild radial-tangential distortion, each camera's intrinsics a little different
// as real units are. studio4 and desk2 have f about 800 px rather than a C920's 900: at 900 px the
// feet of a standing person leave the image from these positions.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "calib/rig.h"

namespace hanimcap::calib {

const std::vector<std::string>& ExampleRigNames();  // {"studio4", "desk2", "mono1", "trio640", "close4", "front3"}

// Throws std::invalid_argument for a name not in ExampleRigNames().
Rig ExampleRig(std::string_view name);

}  // namespace hanimcap::calib
