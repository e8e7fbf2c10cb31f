// H-Anim scene files: X3D 4.0 (HAnim 2.0) and VRML97 (H-Anim 1.1), with visible segment geometry,
// sites, and the motion as TimeSensor + interpolators (and optionally an HAnimMotion node).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "hanim/body.h"
#include "hanim/motion.h"

namespace hanimcap::hanim {

struct SceneOptions {
  std::string humanoid_name = "hanimcap";  // HAnimHumanoid name; DEF names are <name>_<node name>
  std::vector<std::string> info;           // "key=value" strings for the humanoid's info field
  bool segment_geometry = true;            // draw each segment (bones between joint centres)
  bool site_markers = true;                // draw each site as a small sphere
  bool hanim_motion = false;               // X3D only: also write the motion as an HAnimMotion node
  bool loop = true;                        // the TimeSensor loops
};

// X3D 4.0 XML, HAnim 2.0 names, version='2.0', skeletalConfiguration='BASIC'. `motion` may be null
// (a still humanoid in the default pose). Valid against the X3D 4.0 schema.
void WriteX3d(std::ostream& out, const Body& body, const Motion* motion, const SceneOptions& options = {});

// VRML97 with the H-Anim 1.1 PROTOs (Humanoid, Joint, Segment, Site) and 1.1 names.
void WriteVrml(std::ostream& out, const Body& body, const Motion* motion, const SceneOptions& options = {});

}  // namespace hanimcap::hanim
