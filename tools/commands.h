// The hanimcap subcommands. Each Add*Command registers one subcommand whose callback does the job.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace hanimcap::cli {

// A mistake in how the command was called (exit code 2), as opposed to a failure while running
// it (exit code 1).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A --size value, "1280x720"; throws UsageError for anything else (a zero or negative side too).
inline void ParseFrameSize(const std::string& text, int* width, int* height) {
  char x = 0;
  if (std::sscanf(text.c_str(), "%d%c%d", width, &x, height) != 3 || x != 'x' || *width <= 0 || *height <= 0)
    throw UsageError("--size " + text + ": give WIDTHxHEIGHT, e.g. 1280x720");
}

void AddSkeletonCommand(CLI::App& app);
void AddConvertCommand(CLI::App& app);
void AddValidateCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);
void AddInfoCommand(CLI::App& app);
void AddImportCommand(CLI::App& app);
void AddExtractCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddRenderBoardCommand(CLI::App& app);
void AddBoardCommand(CLI::App& app);
// `rig` and its sub-commands (rig convert).
void AddRigCommand(CLI::App& app);
void AddDetectCommand(CLI::App& app);
void AddCalibrateCommand(CLI::App& app);
void AddEvalRigCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddSolveCommand(CLI::App& app);
void AddCalibrateSubjectCommand(CLI::App& app);
// `bench` and its sub-commands (bench detect, bench calib, bench solve).
void AddBenchCommand(CLI::App& app);
void AddDevicesCommand(CLI::App& app);
void AddRecordCommand(CLI::App& app);
void AddLiveCommand(CLI::App& app);

}  // namespace hanimcap::cli
