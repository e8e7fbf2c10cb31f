// hanimcap import VIDEO... --out SESSION: recorded videos (one file per camera: a phone's MP4, a
// webcam's MJPEG AVI) as a session, so that they go through detect, calibrate and solve like a
// capture (capture/video_file_source.h).
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "capture/session_writer.h"
#include "capture/video_file_source.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace hanimcap::cli {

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
    const size_t n = args->videos.size();
    if (!args->names.empty() && args->names.size() != n)
      throw UsageError(std::to_string(args->names.size()) + " --name for " + std::to_string(n) +
                       " video file(s): give one per file, in file order, or none");
    if (!args->offsets.empty() && args->offsets.size() != n)
      throw UsageError(std::to_string(args->offsets.size()) + " --offset for " + std::to_string(n) +
                       " video file(s): give one per file, in file order, or none");
    std::vector<capture::VideoFile> files(n);
    std::set<std::string> names;
    for (size_t i = 0; i < n; ++i) {
      files[i].path = args->videos[i];
      if (!args->names.empty()) {
        files[i].name = args->names[i];
        if (files[i].name.empty() || !names.insert(files[i].name).second)
          throw UsageError("--name " + files[i].name + ": camera names must be non-empty and unique");
      }
      if (!args->offsets.empty()) files[i].offset_s = args->offsets[i];
    }
    // The session stores the bytes; decoding them to gray here would only be thrown away.
    capture::VideoFileSourceOptions options;
    options.decode = false;
    capture::VideoFileSource source(files, options);

    capture::SessionManifest manifest;
    manifest.created_by = "hanimcap 0.1.0 import";
    for (const capture::CameraInfo& info : source.cameras()) manifest.cameras.push_back({info, ""});
    capture::SessionWriter writer(args->out, manifest);

    struct Span {
      int64_t first = std::numeric_limits<int64_t>::max();
      int64_t last = std::numeric_limits<int64_t>::min();
      uint64_t bytes = 0;
    };
    std::vector<Span> spans(n);
    uint64_t estimated = 0;
    for (size_t i = 0; i < n; ++i) estimated += source.estimated_frames(static_cast<int>(i));
    Progress progress("import", args->quiet);
    int done = 0;
    while (std::optional<capture::Frame> f = source.Next()) {
      if (!writer.Append(f->camera, *f)) throw std::runtime_error(writer.error());
      Span& s = spans[f->camera];
      s.first = std::min(s.first, f->t_ns);
      s.last = std::max(s.last, f->t_ns);
      s.bytes += f->data.size();
      ++done;
      progress.Update(done, std::max<int>(done, static_cast<int>(estimated)));
    }
    progress.Finish();
    if (!writer.Close()) throw std::runtime_error(writer.error());
    if (args->quiet) return;

    int64_t first = std::numeric_limits<int64_t>::max(), last = std::numeric_limits<int64_t>::min();
    for (const Span& s : spans) {
      first = std::min(first, s.first);
      last = std::max(last, s.last);
    }
    std::printf("hanimcap import: %s: %zu camera%s, %d frames, %.3f s (%.3f to %.3f s)\n", args->out.c_str(), n,
                n == 1 ? "" : "s", done, 1e-9 * double(last - first), 1e-9 * double(first), 1e-9 * double(last));
    for (size_t i = 0; i < n; ++i) {
      const capture::CameraInfo& cam = source.cameras()[i];
      const capture::VideoFileStats& st = source.stats(static_cast<int>(i));
      const std::string how =
          st.passthrough ? "JPEG packets passed through unchanged"
                         : "decoded and re-encoded as gray JPEG (quality " + std::to_string(options.jpeg_quality) + ")";
      std::printf("  %s: %s (%s, %dx%d, %g fps): %llu frames, %.3f to %.3f s, %s, %.1f MB\n", cam.name.c_str(),
                  cam.device.c_str(), st.codec.c_str(), cam.width, cam.height, cam.fps,
                  static_cast<unsigned long long>(writer.frames_written(static_cast<int>(i))),
                  1e-9 * double(spans[i].first), 1e-9 * double(spans[i].last), how.c_str(),
                  1e-6 * double(spans[i].bytes));
      if (st.extrapolated > 0)
        std::printf(
            "    %llu frame(s) without a container timestamp (the decoder's last): placed 1/fps after the one before\n",
            static_cast<unsigned long long>(st.extrapolated));
    }
  });
}

}  // namespace hanimcap::cli
