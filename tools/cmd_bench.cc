// hanimcap bench KIND ...: accuracy and speed figures as JSON lines on stdout (DESIGN.md's bench
// contract), a table for people on stderr. One sub-command per kind: detect (calib and solve to come).
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/bench_detect.h"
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
  CLI::App* cmd = bench.add_subcommand("detect", "Tag detectors against a rendered session's truth: recall, wrong ids, corner error, speed");
  cmd->add_option("SESSION", args->session, "A rendered session (hanimcap render), with truth/tags.jsonl")->required();
  cmd->add_option("--frames", args->frames, "Use the first N frames (all cameras, in session order); 0: all")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--peer-frames", args->peer_frames,
                  "Frames, spread evenly over those, that the other detectors (apriltag, opencv-aruco-*) see; 0: all")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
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

}  // namespace

void AddBenchCommand(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks: figures as JSON lines on stdout, a table on stderr");
  bench->require_subcommand(1);
  AddBenchDetectCommand(*bench);
}

}  // namespace hanimcap
