// hanimcap render: a synthetic session of a tagged humanoid moving in front of a rig, with ground
// truth (docs/SYNTH.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "calib/rig.h"
#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "hanim/skeleton.h"
#include "hanim/subject.h"
#include "pipeline/motion_files.h"
#include "synth/session_render.h"
#include "synth/subject_variation.h"
#include "tools/commands.h"
#include "tools/progress.h"
#include "util/version.h"

namespace hanimcap::cli {
namespace {

constexpr double kBuiltinSeconds = 4;  // a built-in motion's length when --seconds is not given
constexpr double kBuiltinFps = 30;

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

struct RenderArgs {
  std::string motion;
  std::string rig;
  std::string markers;
  std::string subject;
  bool nominal_subject = false;
  uint64_t seed = 1;
  double noise = synth::SensorOptions{}.read_noise;
  double shot_noise = synth::SensorOptions{}.shot_noise_gain;
  int jpeg_quality = 90;
  bool raw = false;
  int blur = 1;
  double exposure_ms = 10;
  double fps = 0;
  double seconds = 0;
  double drop = synth::TimingOptions{}.drop_probability;
  bool free_running = false;
  double margin = synth::TagPrintOptions{}.margin_cells;
  bool quiet = false;
  std::string out;
};

// The motion: a file if there is one by that name, else a built-in motion (made for the given
// subject's skeleton, LOA 1 otherwise); *fps and *frames as the arguments or the motion say.
hanim::Motion RenderedMotion(const RenderArgs& args, const std::optional<hanim::Subject>& given, double* fps,
                             int* frames) {
  hanim::Motion motion;
  *fps = args.fps;
  if (std::filesystem::is_regular_file(args.motion)) {
    motion = pipeline::ReadMotionFile(args.motion);
    if (*fps <= 0) *fps = motion.fps;
    const double seconds = args.seconds > 0 ? args.seconds : motion.DurationSeconds() + 1 / *fps;
    *frames = std::max(1, static_cast<int>(std::floor(seconds * *fps + 1e-9)));
    return motion;
  }
  const std::vector<std::string> names = hanim::BuiltinMotionNames();
  if (std::find(names.begin(), names.end(), args.motion) == names.end()) {
    throw UsageError("--motion " + args.motion + ": no such file, and not a built-in motion (" + Join(names) + ")");
  }
  if (*fps <= 0) *fps = kBuiltinFps;
  const double seconds = args.seconds > 0 ? args.seconds : kBuiltinSeconds;
  const hanim::Skeleton skeleton = given ? hanim::Skeleton::Build(given->loa, given->table) : hanim::Skeleton::Build(1);
  motion = hanim::BuiltinMotion(args.motion, skeleton, seconds, *fps);
  *frames = motion.num_frames();
  return motion;
}

void Render(const RenderArgs& args) {
  if (!args.subject.empty() && args.nominal_subject)
    throw UsageError("--subject and --nominal-subject exclude each other");

  const calib::Rig rig = calib::ReadRig(args.rig);
  const hanim::MarkerSet markers =
      args.markers == "default" ? hanim::DefaultMarkerSet() : hanim::ReadMarkerSet(args.markers);
  std::optional<hanim::Subject> given;
  if (!args.subject.empty()) {
    given = hanim::ReadSubject(args.subject);
    if (given->markers.tags.empty()) given->markers = markers;  // a subject file may carry scales only
  }

  double fps = 0;
  int frames = 0;
  const hanim::Motion motion = RenderedMotion(args, given, &fps, &frames);

  const hanim::Subject subject = given ? *given
                                 : args.nominal_subject
                                     ? synth::NominalSubject(markers, motion.loa, motion.table)
                                     : synth::DrawSubject(markers, motion.loa, motion.table, args.seed);

  synth::SessionRenderOptions options;
  options.seed = args.seed;
  options.fps = fps;
  options.frames = frames;
  options.format = args.raw ? capture::PixelFormat::kGray8 : capture::PixelFormat::kMjpeg;
  options.jpeg_quality = args.jpeg_quality;
  options.blur_samples = args.blur;
  options.exposure = std::min(args.exposure_ms * 1e-3, 1 / fps);
  options.sensor.read_noise = args.noise;
  options.sensor.shot_noise_gain = args.shot_noise;
  options.timing.drop_probability = args.drop;
  if (args.free_running) options.timing.exposure_phase_max = 1 / options.fps;
  options.studio.print.margin_cells = args.margin;
  options.created_by = util::CreatedBy("render");
  auto progress = std::make_shared<Progress>("render", args.quiet);
  options.progress = [progress](int done, int total) { progress->Update(done, total); };

  const synth::SessionRenderSummary s = synth::RenderSession(args.out, motion, rig, markers, subject, options);
  if (!args.quiet) {
    std::printf(
        "hanimcap render: %s: %d frames x %d camera%s at %g fps, %d images written, %d dropped; %.1f ms per image\n",
        args.out.c_str(), s.frames, s.cameras, s.cameras == 1 ? "" : "s", fps, s.images_written, s.images_dropped,
        s.ms_per_image);
  }
}

void AddRenderOptions(CLI::App* cmd, RenderArgs* args) {
  cmd->add_option("--motion", args->motion,
                  "Motion: a .bvh or .json file, or a built-in motion (" + Join(hanim::BuiltinMotionNames()) + ")")
      ->required();
  cmd->add_option("--rig", args->rig, "Rig file (rig.yaml); e.g. calib/rigs/studio4.yaml")->required();
  cmd->add_option("--markers", args->markers, "Marker set (markers.yaml), or 'default' for the shipped LOA 1 set")
      ->required();
  cmd->add_option("--subject", args->subject, "Subject file (subject.yaml); default: a subject drawn from the seed");
  cmd->add_flag("--nominal-subject", args->nominal_subject,
                "The default body with the tags exactly as the marker set says");
  cmd->add_option("--seed", args->seed, "Seed of everything random (subject, room, noise, timing)")
      ->capture_default_str();
  cmd->add_option("--noise", args->noise, "Gaussian read noise sigma, DN")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--shot-noise", args->shot_noise, "Shot noise gain, DN per electron (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  CLI::Option* quality = cmd->add_option("--jpeg-quality", args->jpeg_quality, "MJPEG quality")
                             ->check(CLI::Range(1, 100))
                             ->capture_default_str();
  cmd->add_flag("--raw", args->raw, "Store raw 8-bit gray frames (GREY) instead of MJPEG")->excludes(quality);
  cmd->add_option("--blur", args->blur, "Motion blur: sub-frames averaged over the exposure (1: none)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--exposure-ms", args->exposure_ms, "Exposure time that motion blur spans, ms")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--fps", args->fps, "Frame rate (default: the motion file's, 30 for a built-in motion)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seconds", args->seconds, "Length (default: the motion file's, 4 s for a built-in motion)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--drop", args->drop, "Probability that a camera drops a frame")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--free-running", args->free_running,
                "Cameras not triggered together (as webcams): each exposes at its own phase within the frame interval");
  cmd->add_option("--print-margin", args->margin,
                  "White margin printed around each tag, in cells beyond the family's border")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "No progress display and no summary");
  cmd->add_option("--out", args->out, "New session folder")->required();
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd =
      app.add_subcommand("render", "Render a synthetic session: a tagged humanoid seen by a rig, with ground truth");
  AddRenderOptions(cmd, args.get());
  cmd->callback([args] { Render(*args); });
}

}  // namespace hanimcap::cli
