// BVH motion files with H-Anim joint names: offsets are centre differences in metres, the rest
// pose is the H-Anim default pose (arms down), the root position is root centre + root translation.
#pragma once

#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hanim/body.h"
#include "hanim/motion.h"
#include "hanim/rotation.h"

namespace hanimcap::hanim {

struct BvhOptions {
  EulerOrder order;                  // rotation channel order of every joint (default ZXY)
  Naming naming = Naming::kHAnim11;  // joint names to write
};

void WriteBvh(std::ostream& out, const Body& body, const Motion& motion, const BvhOptions& options = {});

struct BvhFile {
  Motion motion;                         // at the lowest LOA holding every joint of the file
  std::vector<std::string> joint_names;  // as written in the file, in file order
  std::vector<Eigen::Vector3d> offsets;  // OFFSET of each joint in file order, metres
};

// Reads any channel order (per joint), 1.1 or 2.0 names. Joints of the skeleton the file lacks stay
// at identity. Throws FormatError naming the line on malformed input, an unknown joint, or a
// hierarchy that contradicts H-Anim's.
BvhFile ReadBvh(std::istream& in, const std::string& source_name);

}  // namespace hanimcap::hanim
