// hanimcap import VIDEO... --out SESSION: recorded videos (one file per camera: a phone's MP4, a
// webcam's MJPEG AVI) as a session, so that they go through detect, calibrate and solve like a
// capture (capture/video_file_source.h).
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/video_import.h"
#include "tools/commands.h"
#include "tools/terminal_observer.h"

namespace hanimcap::cli {
namespace {

void PrintSummary(const std::string& out, const pipeline::VideoImport& imported) {
  const size_t n = imported.cameras.size();
  int64_t first = std::numeric_limits<int64_t>::max(), last = std::numeric_limits<int64_t>::min();
  for (const pipeline::ImportedCamera& c : imported.cameras) {
    first = std::min(first, c.first_t_ns);
    last = std::max(last, c.last_t_ns);
  }
  std::printf("hanimcap import: %s: %zu camera%s, %d frames, %.3f s (%.3f to %.3f s)\n", out.c_str(), n,
              n == 1 ? "" : "s", imported.frames, 1e-9 * double(last - first), 1e-9 * double(first),
              1e-9 * double(last));
  for (const pipeline::ImportedCamera& c : imported.cameras) {
    const std::string how = c.stats.passthrough ? "JPEG packets passed through unchanged"
                                                : "decoded and re-encoded as gray JPEG (quality " +
                                                      std::to_string(imported.jpeg_quality) + ")";
    std::printf("  %s: %s (%s, %dx%d, %g fps): %llu frames, %.3f to %.3f s, %s, %.1f MB\n", c.info.name.c_str(),
                c.info.device.c_str(), c.stats.codec.c_str(), c.info.width, c.info.height, c.info.fps,
                static_cast<unsigned long long>(c.frames), 1e-9 * double(c.first_t_ns), 1e-9 * double(c.last_t_ns),
                how.c_str(), 1e-6 * double(c.bytes));
    if (c.stats.extrapolated > 0)
      std::printf(
          "    %llu frame(s) without a container timestamp (the decoder's last): placed 1/fps after the one before\n",
          static_cast<unsigned long long>(c.stats.extrapolated));
  }
}

}  // namespace

void AddImportCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> videos;
    std::vector<std::string> names;
    std::vector<double> offsets;
    bool quiet = false;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("import", "Turn recorded videos (one file per camera) into a session");
  cmd->add_option("VIDEO", args->videos, "Video files, one per camera (MP4, MKV, AVI, MJPEG: what FFmpeg reads)")
      ->required();
  cmd->add_option("--out", args->out, "New session folder")->required();
  cmd->add_option("--name", args->names, "Camera name for each file, in file order (default: cam0, cam1, ...)")
      ->allow_extra_args(false);
  cmd->add_option(
         "--offset", args->offsets,
         "Seconds added to each file's timestamps, in file order: where its first frame is on the session's clock")
      ->allow_extra_args(false);
  cmd->add_flag("--quiet", args->quiet, "No progress display and no summary");
  cmd->callback([args] {
    pipeline::VideoImportOptions options;
    options.videos = args->videos;
    options.names = args->names;
    options.offsets_s = args->offsets;
    options.out = args->out;
    const TerminalObserver terminal(args->quiet);
    options.observer = terminal.observer();
    const pipeline::VideoImport imported = pipeline::ImportVideos(options);
    if (!args->quiet) PrintSummary(args->out, imported);
  });
}

}  // namespace hanimcap::cli
