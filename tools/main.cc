// hanimcap: webcams and AprilTags to H-Anim motion. One subcommand per job; `hanimcap --help`.
//
// Exit codes: 0 success, 1 the job failed (the message says why), 2 the command line is wrong.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "pipeline/option_error.h"
#include "tools/commands.h"
#include "util/version.h"

int main(int argc, char** argv) {
  CLI::App app{"hanimcap: motion capture from webcams and AprilTags to H-Anim (X3D, VRML, BVH)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", hanimcap::util::CreatedBy(""));
  hanimcap::cli::AddSkeletonCommand(app);
  hanimcap::cli::AddConvertCommand(app);
  hanimcap::cli::AddValidateCommand(app);
  hanimcap::cli::AddDemoCommand(app);
  hanimcap::cli::AddInfoCommand(app);
  hanimcap::cli::AddImportCommand(app);
  hanimcap::cli::AddExtractCommand(app);
  hanimcap::cli::AddRenderCommand(app);
  hanimcap::cli::AddRenderBoardCommand(app);
  hanimcap::cli::AddBoardCommand(app);
  hanimcap::cli::AddRigCommand(app);
  hanimcap::cli::AddDetectCommand(app);
  hanimcap::cli::AddCalibrateCommand(app);
  hanimcap::cli::AddEvalRigCommand(app);
  hanimcap::cli::AddCalibrateSubjectCommand(app);
  hanimcap::cli::AddSolveCommand(app);
  hanimcap::cli::AddEvalCommand(app);
  hanimcap::cli::AddDevicesCommand(app);
  hanimcap::cli::AddRecordCommand(app);
  hanimcap::cli::AddLiveCommand(app);
  hanimcap::cli::AddBenchCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here as "errors" with exit code 0.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "hanimcap: %s\nRun with --help for usage.\n", e.what());
    return 2;
  } catch (const hanimcap::cli::UsageError& e) {
    std::fprintf(stderr, "hanimcap: %s\nRun with --help for usage.\n", e.what());
    return 2;
  } catch (const hanimcap::pipeline::OptionError& e) {  // an option that does not fit the input
    std::fprintf(stderr, "hanimcap: %s\nRun with --help for usage.\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hanimcap: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
