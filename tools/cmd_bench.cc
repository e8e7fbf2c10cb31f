// hanimcap bench KIND ...: accuracy and speed figures as JSON lines on stdout (docs/ARCHITECTURE.md's bench
// contract), a table for people on stderr. One sub-command per kind: detect, calib, solve, record.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/calibration_bench.h"
#include "bench/detection_bench.h"
#include "bench/record_bench.h"
#include "bench/solve_bench.h"
#include "tools/commands.h"
#include "tools/progress.h"
#include "tools/terminal_observer.h"

namespace hanimcap::cli {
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
void PrintResults(const std::vector<bench::DetectBenchResult>& results, bool table) {
  for (const bench::DetectBenchResult& r : results) std::printf("%s\n", bench::DetectResultJson(r).c_str());
  std::fflush(stdout);
  std::fprintf(table ? stdout : stderr, "%s", bench::DetectResultTable(results).c_str());
}

void AddBenchDetectCommand(CLI::App& bench) {
  struct Args {
    std::string session;
    int frames = 0;
    int peer_frames = bench::DetectBenchOptions{}.peer_frames;
    std::string methods;
    bool table = false;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  std::string names;
  for (const std::string& n : bench::DetectMethodNames()) names += (names.empty() ? "" : ",") + n;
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
    bench::DetectBenchOptions options;
    options.session = args->session;
    options.frames = args->frames;
    options.peer_frames = args->peer_frames;
    if (!args->methods.empty()) options.methods = SplitList(args->methods);
    if (options.methods.empty()) throw UsageError("--methods: no method given");
    for (const std::string& m : options.methods) {
      try {
        bench::MakeDetectMethod(m, 0);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--methods: ") + e.what());
      }
    }
    auto progress = std::make_shared<Progress>("bench detect", args->quiet);
    options.progress = [progress](int done, int total) { progress->Update(done, total); };
    const std::vector<bench::DetectBenchResult> results = bench::RunDetectBench(options);
    progress->Finish();
    PrintResults(results, args->table);
  });
}

void AddBenchCalibCommand(CLI::App& bench) {
  struct Args {
    bench::CalibBenchOptions options;
    std::string model = "pinhole-radtan";
    bool quiet = false;
    std::string methods;
    bool all_frames = false;
    bool table = false;
  };
  auto args = std::make_shared<Args>();
  bench::CalibBenchOptions& o = args->options;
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
  for (const std::string& n : bench::CalibMethodNames()) names += (names.empty() ? "" : ",") + n;
  cmd->add_option("--methods", args->methods, "Comma-separated methods (default: all): " + names);
  cmd->add_option("--work", o.work_dir,
                  "Folder for the rendered sessions (its aprilgrid/, chessboard/ and mrcal/ are replaced)")
      ->capture_default_str();
  cmd->add_flag("--table", args->table, "Print the table on stdout, after the JSON lines, instead of on stderr");
  cmd->add_flag("--quiet", args->quiet, "No progress display and no stage lines");
  cmd->callback([args, names] {
    bench::CalibBenchOptions options = args->options;
    const TerminalObserver terminal(args->quiet);
    options.observer = terminal.observer();
    if (!calib::ParseCameraModel(args->model, &options.model))
      throw UsageError("--model " + args->model + ": not a camera model (pinhole-radtan, fisheye-equidistant)");
    options.session.held_only = !args->all_frames;
    if (!args->methods.empty()) options.methods = SplitList(args->methods);
    if (options.methods.empty()) throw UsageError("--methods: no method given");
    for (const std::string& m : options.methods) {
      if (std::find(bench::CalibMethodNames().begin(), bench::CalibMethodNames().end(), m) ==
          bench::CalibMethodNames().end())
        throw UsageError("--methods: unknown method " + m + " (" + names + ")");
    }
    const std::vector<bench::CalibBenchResult> results = bench::RunCalibBench(options);
    for (const bench::CalibBenchResult& r : results)
      for (const std::string& line : bench::CalibResultJson(r)) std::printf("%s\n", line.c_str());
    std::fflush(stdout);
    std::fprintf(args->table ? stdout : stderr, "%s", bench::CalibResultTable(results).c_str());
  });
}

void AddBenchSolveCommand(CLI::App& bench) {
  struct Args {
    bench::SolveBenchOptions options;
    std::vector<std::string> camera_sets;
    bool quiet = false;
    bool no_baseline = false;
    bool no_predicted = false;
    bool table = false;
  };
  auto args = std::make_shared<Args>();
  bench::SolveBenchOptions& o = args->options;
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
  cmd->add_flag("--no-predicted-sightings", args->no_predicted,
                "Solve from the detections alone, without the search at the body model's predictions");
  cmd->add_option("--quad-decimate", o.quad_decimate, "The detector's quad search decimation (1: full resolution)")
      ->check(CLI::Range(1.0, 4.0))
      ->capture_default_str();
  cmd->add_option("--work", o.work_dir, "Folder for the rendered sessions (replaced, unless --reuse)")
      ->capture_default_str();
  cmd->add_flag("--reuse", o.reuse, "Keep the motion session an earlier run rendered with the same options");
  cmd->add_flag("--table", args->table, "Print the table on stdout, after the JSON lines, instead of on stderr");
  cmd->add_flag("--quiet", args->quiet, "No progress display and no stage lines");
  cmd->callback([args] {
    bench::SolveBenchOptions options = args->options;
    const TerminalObserver terminal(args->quiet);
    options.observer = terminal.observer();
    options.baseline = !args->no_baseline;
    options.predicted_sightings = !args->no_predicted;
    for (const std::string& set : args->camera_sets) {
      options.camera_sets.push_back(SplitList(set));
      if (options.camera_sets.back().empty()) throw UsageError("--cameras: an empty camera set");
    }
    if (!(options.rom_seconds > 0) || options.walk_seconds < 0 || options.squat_seconds < 0)
      throw UsageError("--rom-seconds must be positive (the subject calibration's frames), the others not negative");
    const bench::SolveBenchReport report = bench::RunSolveBench(options);
    for (const std::string& line : bench::SolveBenchJson(options, report)) std::printf("%s\n", line.c_str());
    std::fflush(stdout);
    std::fprintf(args->table ? stdout : stderr, "%s", bench::SolveBenchTable(report).c_str());
  });
}

void AddBenchRecordCommand(CLI::App& bench) {
  struct Args {
    bench::RecordBenchOptions options;
    std::string size = "1280x720";
    bool quiet = false;
    bool table = false;
  };
  auto args = std::make_shared<Args>();
  bench::RecordBenchOptions& o = args->options;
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
  cmd->add_flag("--quiet", args->quiet, "No status line");
  cmd->callback([args] {
    bench::RecordBenchOptions options = args->options;
    const TerminalObserver terminal(args->quiet);
    options.observer = terminal.observer();
    ParseFrameSize(args->size, &options.width, &options.height);
    const std::vector<bench::RecordBenchResult> results = bench::RunRecordBench(options);
    for (const bench::RecordBenchResult& r : results) std::printf("%s\n", bench::RecordResultJson(r).c_str());
    std::fflush(stdout);
    std::fprintf(args->table ? stdout : stderr, "%s", bench::RecordResultTable(results).c_str());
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

}  // namespace hanimcap::cli
