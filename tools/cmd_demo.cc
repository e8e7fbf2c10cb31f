// hanimcap demo [--out DIR]: the default humanoid and a built-in animation in every output format.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "hanim/body.h"
#include "hanim/builtin_motions.h"
#include "pipeline/motion_files.h"
#include "tools/commands.h"

namespace hanimcap::cli {

void AddDemoCommand(CLI::App& app) {
  struct Args {
    std::string out = "out";
    std::string motion = "wave";
    int loa = 1;
    double seconds = 4;
    double fps = 30;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("demo", "Write the default humanoid and a built-in animation as X3D, VRML, BVH, JSON");
  cmd->add_option("--out", args->out, "Output folder")->capture_default_str();
  cmd->add_option("--motion", args->motion, "Built-in motion")
      ->check(CLI::IsMember(hanim::BuiltinMotionNames()))
      ->capture_default_str();
  cmd->add_option("--loa", args->loa, "Level of articulation")->check(CLI::Range(0, 3))->capture_default_str();
  cmd->add_option("--seconds", args->seconds, "Length of the animation")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--fps", args->fps, "Frame rate")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->callback([args] {
    const hanim::Body body(hanim::Skeleton::Build(args->loa));
    const hanim::Motion motion = hanim::BuiltinMotion(args->motion, body.skeleton(), args->seconds, args->fps);
    pipeline::MotionWriteOptions options;
    options.scene.info = {"authorName=hanimcap demo", "motion=" + args->motion};
    const std::filesystem::path dir(args->out);
    const std::string stem = "hanim-loa" + std::to_string(args->loa);
    pipeline::WriteMotionFile((dir / (stem + ".x3d")).string(), body, nullptr, options);
    for (const char* ext : {".x3d", ".wrl", ".bvh", ".json"}) {
      pipeline::WriteMotionFile((dir / (args->motion + ext)).string(), body, &motion, options);
    }
    std::printf("hanimcap demo: the default H-Anim humanoid (LOA %d, %d joints) and a %.1f s '%s' animation\n",
                args->loa, body.num_joints(), motion.DurationSeconds(), args->motion.c_str());
    std::printf("  %s   the humanoid in its default pose (X3D 4.0, HAnim 2.0)\n", (dir / (stem + ".x3d")).c_str());
    for (const char* ext : {".x3d", ".wrl", ".bvh", ".json"}) {
      std::printf("  %s\n", (dir / (args->motion + ext)).c_str());
    }
    std::printf("Open the .x3d in an X3D browser (X_ITE, view3dscene) or import the .bvh in Blender.\n");
  });
}

}  // namespace hanimcap::cli
