// hanimcap render-board: a synthetic calibration session, an AprilGrid board carried through the
// views of a rig's cameras, with ground truth (docs/SYNTH.md).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "calib/board.h"
#include "calib/rig.h"
#include "pipeline/board_session.h"
#include "synth/board_motion.h"
#include "synth/board_render.h"
#include "tools/commands.h"
#include "tools/progress.h"
#include "util/version.h"

namespace hanimcap::cli {

void AddRenderBoardCommand(CLI::App& app) {
  struct Args {
    std::string board;
    std::string rig;
    pipeline::BoardSessionSettings settings;
    bool quiet = false;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "render-board",
      "Render a synthetic calibration session: an AprilGrid board carried through a rig's views, with ground truth");
  cmd->add_option("--board", args->board, "Board file (board.yaml); e.g. calib/boards/a3.yaml")->required();
  cmd->add_option("--rig", args->rig, "Rig file (rig.yaml); e.g. calib/rigs/studio4.yaml")->required();
  cmd->add_option("--views", args->settings.views_per_camera, "Poses held in front of each camera")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--pair-views", args->settings.views_per_pair,
                  "Poses held where two cameras both see the board, per pair that can")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", args->settings.seed, "Seed of everything random (board poses, room, noise, timing)")
      ->capture_default_str();
  cmd->add_option("--fps", args->settings.fps, "Frame rate")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--noise", args->settings.noise, "Gaussian read noise sigma, DN")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  CLI::Option* quality = cmd->add_option("--jpeg-quality", args->settings.jpeg_quality, "MJPEG quality")
                             ->check(CLI::Range(1, 100))
                             ->capture_default_str();
  cmd->add_flag("--raw", args->settings.raw, "Store raw 8-bit gray frames (GREY) instead of MJPEG")->excludes(quality);
  cmd->add_flag(
      "--held-only", args->settings.held_only,
      "Record one frame per held pose (its last), as a recorder that keeps the still frames: a small session");
  cmd->add_flag("--quiet", args->quiet, "No progress display and no summary");
  cmd->add_option("--out", args->out, "New session folder")->required();
  cmd->callback([args] {
    const calib::Board board = calib::ReadBoard(args->board);
    const calib::Rig rig = calib::ReadRig(args->rig);
    const synth::BoardMotion motion = pipeline::PlanBoardSession(board, rig, args->settings);
    synth::SessionRenderOptions options =
        pipeline::BoardSessionRenderOptions(args->settings, motion, util::CreatedBy("render-board"));
    auto progress = std::make_shared<Progress>("render-board", args->quiet);
    options.progress = [progress](int done, int total) { progress->Update(done, total); };

    const synth::SessionRenderSummary s = synth::RenderBoardSession(args->out, board, rig, motion, options);
    if (!args->quiet) {
      std::printf(
          "hanimcap render-board: %s: %zu board poses, %.1f s, %d frames x %d camera%s at %g fps, %d images written, "
          "%d dropped; %.1f ms per image\n",
          args->out.c_str(), motion.keys.size(), motion.duration, s.frames, s.cameras, s.cameras == 1 ? "" : "s",
          args->settings.fps, s.images_written, s.images_dropped, s.ms_per_image);
    }
  });
}

}  // namespace hanimcap::cli
