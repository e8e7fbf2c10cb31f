// Motion files by extension: .x3d (X3D 4.0, HAnim 2.0), .wrl (VRML97, H-Anim 1.1), .bvh, .json: what
// the solve, live, convert and skeleton jobs write, and convert reads.
#pragma once

#include <optional>
#include <string>

#include "hanim/body.h"
#include "hanim/motion.h"
#include "hanim/rotation.h"
#include "hanim/scene_writer.h"

namespace hanimcap::pipeline {

struct MotionWriteOptions {
  std::optional<hanim::Naming> naming;  // default per format: 2.0 for X3D 4.0, 1.1 otherwise
  hanim::EulerOrder bvh_order;          // BVH rotation channel order (ZXY)
  hanim::SceneOptions scene;            // X3D / VRML
};

// Writes `motion` (or, when null, the body in its default pose) to `path`, choosing the format by
// the extension. Throws OptionError (pipeline/option_error.h) for an unknown extension or a naming
// the format cannot carry.
void WriteMotionFile(const std::string& path, const hanim::Body& body, const hanim::Motion* motion,
                     const MotionWriteOptions& options);

// Reads a .bvh or .json motion; throws OptionError for another extension and hanim::FormatError
// naming the line on bad content.
hanim::Motion ReadMotionFile(const std::string& path);

// "1.1" or "2.0"; nullopt for an empty string (the format's default).
std::optional<hanim::Naming> ParseNaming(const std::string& edition);

}  // namespace hanimcap::pipeline
