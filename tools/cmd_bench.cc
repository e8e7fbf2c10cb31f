// hanimcap bench KIND ...: accuracy and speed figures as JSON lines on stdout (DESIGN.md's bench
// contract), a table for people on stderr. One sub-command per kind: detect, calib, solve, record.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/bench_calib.h"
#include "tools/bench_detect.h"
#include "tools/bench_record.h"
#include "tools/bench_solve.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace hanimcap {
namespace {

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// The table goes to stdout with --table (for a person at the terminal), else to stderr so that
// stdout stays JSON lines.
void PrintResults(const std::vector<DetectBenchResult>& results, bool table) {
  for (const DetectBenchResult& r : results) std::printf("%s\n", DetectResultJson(r).c_str());
  std::fflush(stdout);
  std::fprintf(table ? stdout : stderr, "%s", DetectResultTable(results).c_str());
}

void AddBenchDetectCommand(CLI::App& bench) {
  struct Args {
    std::string session;
    int frames = 0;
    int peer_frames = DetectBenchOptions{}.peer_frames;
    std::string methods;
    bool table = false;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  std::string names;
  for (const std::string& n : DetectMethodNames()) names += (names.empty() ? "" : ",") + n;
  CLI::App* cmd = bench.add_subcommand(
      "detect", "Tag detectors against a rendered session's truth: recall, wrong ids, corner error, speed");
  cmd->add_option("SESSION", args->session, "A rendered session (hanimcap render), with truth/tags.jsonl")->required();
  cmd->add_option("--frames", args->frames, "Use the first N frames (all cameras, in session order); 0: all")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--peer-frames", args->peer_frames,
                  "Frames, spread evenly over those, that the other detectors (apriltag, opencv-aruco-*) see; 0: all")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--methods", args->methods, "Comma-separated methods (default: all): " + names);
  cmd->add_flag("--table", args->table, "Print the table on stdout, after the JSON lines, instead of on stderr");
  cmd->add_flag("--quiet", args->quiet, "No progress display");
  cmd->callback([args] {
    DetectBenchOptions options;
    options.session = args->session;
    options.frames = args->frames;
    options.peer_frames = args->peer_frames;
    if (!args->methods.empty()) options.methods = SplitList(args->methods);
    if (options.methods.empty()) throw UsageError("--methods: no method given");
    for (const std::string& m : options.methods) {
      try {
        MakeDetectMethod(m, 0);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--methods: ") + e.what());
      }
    }
    auto progress = std::make_shared<Progress>("bench detect", args->quiet);
    options.progress = [progress](int done, int total) { progress->Update(done, total); };
    const std::vector<DetectBenchResult> results = RunDetectBench(options);
    progress->Finish();
    PrintResults(results, args->table);
  });
}

void AddBenchCalibCommand(CLI::App& bench) {
  struct Args {
    CalibBenchOptions options;
    std::string model = "pinhole-radtan";
    std::string methods;
    bool all_frames = false;
    bool table = false;
  };
  auto args = std::make_shared<Args>();
  CalibBenchOptions& o = args->options;
  CLI::App* cmd = bench.add_subcommand(
      "calib",
      "Calibration against a rendered session's truth, with OpenCV (chessboard) and mrcal on the same board poses");
  cmd->add_option("--rig", o.rig_file, "The true rig (3 cameras or more: the scores align on the camera centres)")
      ->capture_default_str();
  cmd->add_option("--board", o.board_file, "The AprilGrid board (board.yaml)")->capture_default_str();
  cmd->add_option("--views", o.session.views_per_camera, "Board poses held in front of each camera")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--pair-views", o.session.views_per_pair, "Poses held where two cameras both see the board, per pair")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", o.session.seed, "Seed of the board poses, room, noise and timing")->capture_default_str();
  cmd->add_option("--noise", o.session.noise, "Gaussian read noise sigma, DN")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--jpeg-quality", o.session.jpeg_quality, "MJPEG quality")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_flag("--all-frames", args->all_frames,
                "Render every frame of the carried board (30 times the frames), not only one per held pose");
  cmd->add_option("--model", args->model, "Camera model: pinhole-radtan or fisheye-equidistant")->capture_default_str();
  std::string names;
  for (const std::string& n : CalibMethodNames()) names += (names.empty() ? "" : ",") + n;
  cmd->add_option("--methods", args->methods, "Comma-separated methods (default: all): " + names);
  cmd->add_option("--work", o.work_dir,
                  "Folder for the rendered sessions (its aprilgrid/, chessboard/ and mrcal/ are replaced)")
      ->capture_default_str();
  cmd->add_flag("--table", args->table, "Print the table on stdout, after the JSON lines, instead of on stderr");
  cmd->add_flag("--quiet", o.quiet, "No progress display and no stage lines");
  cmd->callback([args, names] {
    CalibBenchOptions options = args->options;
    if (!calib::ParseCameraModel(args->model, &options.model))
      throw UsageError("--model " + args->model + ": not a camera model (pinhole-radtan, fisheye-equidistant)");
    options.session.held_only = !args->all_frames;
    if (!args->methods.empty()) options.methods = SplitList(args->methods);
    if (options.methods.empty()) throw UsageError("--methods: no method given");
    for (const std::string& m : options.methods) {
      if (std::find(CalibMethodNames().begin(), CalibMethodNames().end(), m) == CalibMethodNames().end())
        throw UsageError("--methods: unknown method " + m + " (" + names + ")");
    }
    const std::vector<CalibBenchResult> results = RunCalibBench(options);
    for (const CalibBenchResult& r : results)
      for (const std::string& line : CalibResultJson(r)) std::printf("%s\n", line.c_str());
    std::fflush(stdout);
    std::fprintf(args->table ? stdout : stderr, "%s", CalibResultTable(results).c_str());
  });
}

void AddBenchSolveCommand(CLI::App& bench) {
  struct Args {
    SolveBenchOptions options;
    std::vector<std::string> camera_sets;
    bool no_baseline = false;
    bool table = false;
  };
  auto args = std::make_shared<Args>();
  SolveBenchOptions& o = args->options;
  CLI::App* cmd = bench.add_subcommand(
      "solve",
      "The whole pipeline against a rendered session's truth: our solver and triangulate-then-fit, per camera set");
  cmd->add_option("--scenario", o.scenario, "Name of the scenario in the results")->capture_default_str();
  cmd->add_option("--rig", o.rig_file, "The true rig")->capture_default_str();
  cmd->add_option("--markers", o.markers_file, "The marker set as specified (markers.yaml)")->capture_default_str();
  cmd->add_option("--board", o.board_file, "The board of the rig's calibration session")->capture_default_str();
  cmd->add_option("--rom-seconds", o.rom_seconds, "Range of motion (the subject calibration's frames)")
      ->capture_default_str();
  cmd->add_option("--walk-seconds", o.walk_seconds, "Walk after it")->capture_default_str();
  cmd->add_option("--squat-seconds", o.squat_seconds, "Squats at the end")->capture_default_str();
  cmd->add_option("--fps", o.fps, "Frame rate of the cameras")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--seed", o.seed, "Seed of the subject, room, noise and timing")->capture_default_str();
  cmd->add_option("--noise", o.noise, "Gaussian read noise sigma, DN")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--jpeg-quality", o.jpeg_quality, "MJPEG quality")->check(CLI::Range(1, 100))->capture_default_str();
  cmd->add_option("--calib-views", o.calibration.views_per_camera,
                  "Board poses per camera in the rig's calibration session")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_flag("--true-rig", o.true_rig, "Solve with the true rig instead of calibrating it");
  cmd->add_flag("--true-subject", o.true_subject, "Solve with the true subject instead of calibrating it");
  cmd->add_option("--cameras", args->camera_sets,
                  "A camera set, comma-separated names (repeatable); default: all, the first two, the first one");
  cmd->add_flag("--no-baseline", args->no_baseline, "Skip triangulate-then-fit");
  cmd->add_flag("--smooth", o.smooth, "Our solver's smoothing pass");
  cmd->add_option("--quad-decimate", o.quad_decimate, "The detector's quad search decimation (1: full resolution)")
      ->check(CLI::Range(1.0, 4.0))
      ->capture_default_str();
  cmd->add_option("--work", o.work_dir, "Folder for the rendered sessions (replaced, unless --reuse)")
      ->capture_default_str();
  cmd->add_flag("--reuse", o.reuse, "Keep the motion session an earlier run rendered with the same options");
  cmd->add_flag("--table", args->table, "Print the table on stdout, after the JSON lines, instead of on stderr");
  cmd->add_flag("--quiet", o.quiet, "No progress display and no stage lines");
  cmd->callback([args] {
    SolveBenchOptions options = args->options;
    options.baseline = !args->no_baseline;
    for (const std::string& set : args->camera_sets) {
      options.camera_sets.push_back(SplitList(set));
      if (options.camera_sets.back().empty()) throw UsageError("--cameras: an empty camera set");
    }
    if (!(options.rom_seconds > 0) || options.walk_seconds < 0 || options.squat_seconds < 0)
      throw UsageError("--rom-seconds must be positive (the subject calibration's frames), the others not negative");
    const SolveBenchReport report = RunSolveBench(options);
    for (const std::string& line : SolveBenchJson(options, report)) std::printf("%s\n", line.c_str());
    std::fflush(stdout);
    std::fprintf(args->table ? stdout : stderr, "%s", SolveBenchTable(report).c_str());
  });
}

void AddBenchRecordCommand(CLI::App& bench) {
  struct Args {
    RecordBenchOptions options;
    std::string size = "1280x720";
    bool table = false;
  };
  auto args = std::make_shared<Args>();
  RecordBenchOptions& o = args->options;
  CLI::App* cmd = bench.add_subcommand(
      "record", "Recording fake MJPEG cameras in real time: drops and CPU per frame, against OpenCV decode + encode");
  cmd->add_option("--cameras", o.cameras, "Fake cameras")->check(CLI::Range(1, 16))->capture_default_str();
  cmd->add_option("--size", args->size, "Frame size")->capture_default_str();
  cmd->add_option("--fps", o.fps, "Frame rate")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--seconds", o.seconds, "Seconds recorded")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--content", o.content, "What the fakes play: pattern, or SESSION[@CAMERA]")->capture_default_str();
  cmd->add_option("--work", o.work, "Folder for the recorded session (default: a temporary one, removed)");
  cmd->add_option("--peer-frames", o.peer_frames, "Frames the OpenCV peer encodes")->capture_default_str();
  cmd->add_flag("--table", args->table, "Print the table on stdout, after the JSON lines, instead of on stderr");
  cmd->add_flag("--quiet", o.quiet, "No status line");
  cmd->callback([args] {
    RecordBenchOptions options = args->options;
    ParseFrameSize(args->size, &options.width, &options.height);
    const std::vector<RecordBenchResult> results = RunRecordBench(options);
    for (const RecordBenchResult& r : results) std::printf("%s\n", RecordResultJson(r).c_str());
    std::fflush(stdout);
    std::fprintf(args->table ? stdout : stderr, "%s", RecordResultTable(results).c_str());
  });
}

}  // namespace

void AddBenchCommand(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks: figures as JSON lines on stdout, a table on stderr");
  bench->require_subcommand(1);
  AddBenchDetectCommand(*bench);
  AddBenchCalibCommand(*bench);
  AddBenchSolveCommand(*bench);
  AddBenchRecordCommand(*bench);
}

}  // namespace hanimcap
