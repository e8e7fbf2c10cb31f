// hanimcap board --board BOARD.yaml --out FILE.{svg,pdf,png} [--dpi N] [--paper P]: a calibration
// board to print at true scale (docs/CALIBRATION.md).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "calib/board.h"
#include "calib/board_print.h"
#include "tools/commands.h"
#include "util/text_file.h"

namespace hanimcap::cli {

void AddBoardCommand(CLI::App& app) {
  struct Args {
    std::string board;
    std::string out;
    std::string paper;
    double dpi = calib::BoardPrintOptions{}.dpi;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("board", "Write a calibration board (AprilGrid) to print at true scale");
  cmd->add_option("--board", args->board,
                  "Board file: hanimcap's board.yaml or Kalibr's aprilgrid.yaml (calib/boards/)")
      ->required();
  cmd->add_option("--out", args->out, "Output: .svg, .pdf or .png")->required();
  cmd->add_option("--dpi", args->dpi, "PNG resolution (written into the file)")
      ->check(CLI::Range(10.0, 1200.0))
      ->capture_default_str();
  cmd->add_option("--paper", args->paper, "Paper, instead of the board file's (or the smallest A size that fits)")
      ->check(CLI::IsMember({"a4", "a3", "a2", "a1", "a0", "letter"}));
  cmd->callback([args] {
    const std::string ext = util::Extension(args->out);
    if (ext != "svg" && ext != "pdf" && ext != "png")
      throw UsageError("--out " + args->out + ": use .svg, .pdf or .png");
    const calib::Board board = calib::ReadBoard(args->board);
    calib::BoardPage page;
    try {
      page = calib::LayOutBoard(board, args->paper);
      calib::PrintBoard(board, args->out, {args->paper, args->dpi});
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(args->board + ": " + e.what());
    }
    std::printf("wrote %s: %s %s, %d tags %s %d-%d of %g mm\n", args->out.c_str(), page.paper.c_str(),
                page.landscape ? "landscape" : "portrait", calib::NumTags(board), board.family.c_str(), board.first_id,
                board.first_id + calib::NumTags(board) - 1, 1000 * board.tag_size);
    std::printf("print at 100 %% (no fit-to-page) and check that the ruler measures 10 cm\n");
  });
}

}  // namespace hanimcap::cli
