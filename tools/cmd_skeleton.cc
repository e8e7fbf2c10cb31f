// hanimcap skeleton [--loa N] [--hanim 1.1|2.0] [--table annex|corrected] --out FILE.{x3d,wrl,bvh,json}
#include <cstdio>
#include <memory>

#include "hanim/body.h"
#include "pipeline/motion_files.h"
#include "tools/commands.h"

namespace hanimcap::cli {

void AddSkeletonCommand(CLI::App& app) {
  struct Args {
    int loa = 1;
    std::string edition;
    std::string table = "corrected";
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("skeleton", "Write the default H-Anim humanoid (default pose) at one LOA");
  cmd->add_option("--loa", args->loa, "Level of articulation")->check(CLI::Range(0, 3))->capture_default_str();
  cmd->add_option("--hanim", args->edition, "Names of H-Anim 1.1 or HAnim 2.0 (default: 2.0 for .x3d, else 1.1)")
      ->check(CLI::IsMember({"1.1", "2.0"}));
  cmd->add_option("--table", args->table, "Annex values as printed, or with the errata corrected")
      ->check(CLI::IsMember({"annex", "corrected"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Output file: .x3d, .wrl, .bvh or .json")->required();
  cmd->callback([args] {
    hanim::Table table;
    hanim::ParseTable(args->table, &table);
    const hanim::Body body(hanim::Skeleton::Build(args->loa, table));
    pipeline::MotionWriteOptions options;
    options.naming = pipeline::ParseNaming(args->edition);
    pipeline::WriteMotionFile(args->out, body, nullptr, options);
    std::printf("wrote %s (LOA %d, %d joints, %zu sites, height %.3f m)\n", args->out.c_str(), args->loa,
                body.num_joints(), body.skeleton().sites().size(), body.Height());
  });
}

}  // namespace hanimcap::cli
