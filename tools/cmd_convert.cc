// hanimcap convert IN.{bvh,json} --out OUT.{x3d,wrl,bvh,json} [--out ...]
#include <cstdio>
#include <memory>

#include "hanim/body.h"
#include "hanim/rotation.h"
#include "pipeline/motion_files.h"
#include "tools/commands.h"

namespace hanimcap::cli {

void AddConvertCommand(CLI::App& app) {
  struct Args {
    std::string in;
    std::vector<std::string> outs;
    std::string order = "ZXY";
    std::string edition;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a motion between BVH, JSON, X3D and VRML");
  cmd->add_option("input", args->in, "Motion to read: .bvh or .json")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", args->outs, "Output file(s): .x3d, .wrl, .bvh or .json")->required();
  cmd->add_option("--order", args->order, "BVH rotation channel order, e.g. ZXY, XYZ, ZYZ")->capture_default_str();
  cmd->add_option("--hanim", args->edition, "Joint names for BVH: 1.1 or 2.0")->check(CLI::IsMember({"1.1", "2.0"}));
  cmd->callback([args] {
    pipeline::MotionWriteOptions options;
    const auto order = hanim::ParseEulerOrder(args->order);
    if (!order) throw UsageError("--order: '" + args->order + "' is not an Euler axis order such as ZXY");
    options.bvh_order = *order;
    options.naming = pipeline::ParseNaming(args->edition);
    const hanim::Motion motion = pipeline::ReadMotionFile(args->in);
    const hanim::Body body(hanim::Skeleton::Build(motion.loa, motion.table));
    hanim::CheckMotion(motion, body.skeleton());
    for (const std::string& out : args->outs) {
      pipeline::WriteMotionFile(out, body, &motion, options);
      std::printf("wrote %s (%d frames, LOA %d)\n", out.c_str(), motion.num_frames(), motion.loa);
    }
  });
}

}  // namespace hanimcap::cli
