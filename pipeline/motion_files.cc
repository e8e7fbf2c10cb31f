#include "pipeline/motion_files.h"

#include <fstream>

#include "hanim/bvh.h"
#include "hanim/format_error.h"
#include "hanim/motion_json.h"
#include "pipeline/option_error.h"
#include "util/text_file.h"

namespace hanimcap::pipeline {
namespace {

// A still humanoid as a one-frame motion, for the formats that always carry frames.
hanim::Motion StillMotion(const hanim::Body& body) {
  hanim::Motion m;
  m.loa = body.skeleton().loa();
  m.table = body.skeleton().table();
  hanim::AddFrame(&m, 0, hanim::Pose::Identity(body.num_joints()));
  return m;
}

}  // namespace

std::optional<hanim::Naming> ParseNaming(const std::string& edition) {
  if (edition == "1.1") return hanim::Naming::kHAnim11;
  if (edition == "2.0") return hanim::Naming::kHAnim20;
  if (edition.empty()) return std::nullopt;
  throw OptionError("hanim", "--hanim: '" + edition + "' is neither 1.1 nor 2.0");
}

void WriteMotionFile(const std::string& path, const hanim::Body& body, const hanim::Motion* motion,
                     const MotionWriteOptions& options) {
  const std::string ext = util::Extension(path);
  const hanim::Motion still = StillMotion(body);
  const hanim::Motion& frames = motion ? *motion : still;
  if (ext == "x3d") {
    if (options.naming == hanim::Naming::kHAnim11) {
      throw OptionError("out", "X3D 4.0 carries HAnim 2.0 names only; write H-Anim 1.1 as .wrl (" + path + ")");
    }
    util::WriteFileAtomically(path, [&](std::ostream& out) { hanim::WriteX3d(out, body, motion, options.scene); });
  } else if (ext == "wrl") {
    if (options.naming == hanim::Naming::kHAnim20) {
      throw OptionError("out", "VRML97 carries H-Anim 1.1 names only; write HAnim 2.0 as .x3d (" + path + ")");
    }
    util::WriteFileAtomically(path, [&](std::ostream& out) { hanim::WriteVrml(out, body, motion, options.scene); });
  } else if (ext == "bvh") {
    hanim::BvhOptions bvh;
    bvh.order = options.bvh_order;
    bvh.naming = options.naming.value_or(hanim::Naming::kHAnim11);
    util::WriteFileAtomically(path, [&](std::ostream& out) { hanim::WriteBvh(out, body, frames, bvh); });
  } else if (ext == "json") {
    if (options.naming == hanim::Naming::kHAnim20)
      throw OptionError("out", "the JSON motion format uses H-Anim 1.1 names");
    util::WriteFileAtomically(path, [&](std::ostream& out) { hanim::WriteMotionJson(out, frames); });
  } else {
    throw OptionError("out", "cannot tell the format of " + path + ": use .x3d, .wrl, .bvh or .json");
  }
}

hanim::Motion ReadMotionFile(const std::string& path) {
  const std::string ext = util::Extension(path);
  if (ext != "bvh" && ext != "json") throw OptionError("in", "cannot read motion from " + path + ": use .bvh or .json");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  return ext == "bvh" ? hanim::ReadBvh(in, path).motion : hanim::ReadMotionJson(in, path);
}

}  // namespace hanimcap::pipeline
