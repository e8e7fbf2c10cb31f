// Printed boards at true scale: the PNG decodes with apriltag 3.3 with every corner where the
// board's geometry puts it, the SVG's cells sit at their exact positions on a page of the paper's
// size in mm, the PDF's page is the paper in points; and `hanimcap board` on good and bad files.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>

#include "calib/board.h"
#include "calib/board_print.h"
#include "tests/option_check_util.h"
#include "tests/test_util.h"

namespace hanimcap::calib {
namespace {

namespace fs = std::filesystem;
using test_util::Hanimcap;

const std::string kBoards = std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/";

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class BoardPrint : public test_util::TempDirTest {};

TEST_F(BoardPrint, PngDecodesWithCornersAtTheBoardGeometry) {
  const Board board = ReadBoard(kBoards + "a4.yaml");
  constexpr double kDpi = 100;  // 1 mm = 3.94 px; a 38 mm tag is 150 px, a cell 18.7 px
  const std::string path = (dir_ / "a4.png").string();
  PrintBoard(board, path, {"", kDpi});
  const BoardPage page = LayOutBoard(board);
  const double px_per_mm = kDpi / 25.4;

  const std::string bytes = Slurp(path);
  ASSERT_GT(bytes.size(), 45u);
  EXPECT_EQ(bytes.substr(37, 4), "pHYs");  // right after IHDR
  const auto u32 = [&](size_t at) {
    return (uint32_t(uint8_t(bytes[at])) << 24) | (uint32_t(uint8_t(bytes[at + 1])) << 16) |
           (uint32_t(uint8_t(bytes[at + 2])) << 8) | uint32_t(uint8_t(bytes[at + 3]));
  };
  EXPECT_EQ(u32(41), 3937u);  // pixels per metre at 100 dpi
  EXPECT_EQ(u32(45), 3937u);

  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty()) << "OpenCV cannot read " << path;
  EXPECT_EQ(image.cols, std::lround(210 * px_per_mm));
  EXPECT_EQ(image.rows, std::lround(297 * px_per_mm));

  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  detector->nthreads = 1;
  image_u8_t im{image.cols, image.rows, static_cast<int32_t>(image.step), image.data};
  zarray_t* detections = apriltag_detector_detect(detector, &im);
  std::map<int, int> found;
  double worst = 0;
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* d;
    zarray_get(detections, i, &d);
    ++found[d->id];
    EXPECT_EQ(d->hamming, 0) << d->id;
    if (!HasTag(board, d->id)) continue;
    const auto corners = TagCorners(board, d->id);
    for (int k = 0; k < 4; ++k) {
      // Page mm -> pixel: apriltag's coordinates put the top-left pixel's corner at (0, 0), i.e.
      // they are OpenCV's + 0.5, which is exactly mm * px_per_mm.
      const Eigen::Vector2d expected = BoardToPage(page, corners[k]) * px_per_mm;
      worst = std::max(worst, (Eigen::Vector2d(d->p[k][0], d->p[k][1]) - expected).norm());
    }
  }
  std::printf("apriltag on the A4 PNG at 100 dpi: %zu ids, worst corner %.3f px\n", found.size(), worst);
  EXPECT_EQ(found.size(), static_cast<size_t>(NumTags(board)));
  for (int id = board.first_id; id < board.first_id + NumTags(board); ++id) EXPECT_EQ(found[id], 1) << id;
  // Measured: 0.31 px (apriltag's edge refinement on antialiased cell edges, default quad_decimate
  // 2); a misplaced cell or a wrong corner order is tens of pixels.
  EXPECT_LT(worst, 0.5);

  // Every cell of every tag at its place: the pixel at each cell's centre has the cell's colour.
  int wrong_cells = 0;
  const double cell_mm = 1000 * board.tag_size / family->width_at_border;
  for (int id = board.first_id; id < board.first_id + NumTags(board); ++id) {
    image_u8_t* tag = apriltag_to_image(family, id);
    const Eigen::Vector2d top_left = BoardToPage(page, TagCorners(board, id)[3]);
    const int offset = (family->total_width - family->width_at_border) / 2;
    for (int r = 0; r < tag->height; ++r) {
      for (int c = 0; c < tag->width; ++c) {
        const Eigen::Vector2d centre =
            (top_left + cell_mm * Eigen::Vector2d(c - offset + 0.5, r - offset + 0.5)) * px_per_mm;
        const int value = image.at<uint8_t>(static_cast<int>(centre.y()), static_cast<int>(centre.x()));
        const bool white = tag->buf[r * tag->stride + c] > 127;
        wrong_cells += white ? value < 250 : value > 5;
      }
    }
    image_u8_destroy(tag);
  }
  EXPECT_EQ(wrong_cells, 0);

  apriltag_detections_destroy(detections);
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
}

TEST_F(BoardPrint, SvgPageInMmWithEveryCellAtItsPlace) {
  const Board board = ReadBoard(kBoards + "a3.yaml");
  const std::string path = (dir_ / "a3.svg").string();
  PrintBoard(board, path);
  const std::string svg = Slurp(path);
  EXPECT_NE(svg.find("width=\"297mm\" height=\"420mm\" viewBox=\"0 0 297 420\""), std::string::npos)
      << svg.substr(0, 300);

  // Cairo writes each filled cell as a closed subpath "M x0 y0 L x1 y0 L x1 y1 L x0 y1 Z" in user
  // units, which are mm here, after rounding it to its 24.8 fixed point: to 1/256 mm (4 um, a tenth
  // of a printer's dot; neighbouring cells still share their edges exactly).
  const std::regex rect(R"(M ([-\d.]+) ([-\d.]+) L ([-\d.]+) ([-\d.]+) L ([-\d.]+) ([-\d.]+) L ([-\d.]+) ([-\d.]+) Z)");
  std::set<std::pair<long, long>> corners;  // top-left corners of the drawn rectangles, in 1/256 mm
  const auto key = [](double x, double y) { return std::make_pair(std::lround(x * 256), std::lround(y * 256)); };
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), rect); it != std::sregex_iterator(); ++it) {
    corners.insert(key(std::stod((*it)[1]), std::stod((*it)[2])));
  }
  const BoardPage page = LayOutBoard(board);
  apriltag_family_t* family = tag36h11_create();
  const double cell_mm = 1000 * board.tag_size / family->width_at_border;
  const int offset = (family->total_width - family->width_at_border) / 2;
  int black = 0, missing = 0;
  for (int id = board.first_id; id < board.first_id + NumTags(board); ++id) {
    image_u8_t* tag = apriltag_to_image(family, id);
    const Eigen::Vector2d top_left = BoardToPage(page, TagCorners(board, id)[3]);
    for (int r = 0; r < tag->height; ++r) {
      for (int c = 0; c < tag->width; ++c) {
        if (tag->buf[r * tag->stride + c] > 127) continue;
        ++black;
        const Eigen::Vector2d corner = top_left + cell_mm * Eigen::Vector2d(c - offset, r - offset);
        bool hit = false;
        for (long dx = -1; dx <= 1 && !hit; ++dx)
          for (long dy = -1; dy <= 1 && !hit; ++dy) {
            const auto k = key(corner.x(), corner.y());
            hit = corners.count({k.first + dx, k.second + dy}) > 0;
          }
        missing += !hit;
      }
    }
    image_u8_destroy(tag);
  }
  tag36h11_destroy(family);
  EXPECT_GT(black, 35 * 28);  // the 28-cell black ring of each tag, and data cells
  EXPECT_EQ(missing, 0) << "of " << black << " black cells";
}

TEST_F(BoardPrint, PdfPageIsThePaperInPoints) {
  const std::string path = (dir_ / "a4.pdf").string();
  PrintBoard(ReadBoard(kBoards + "a4.yaml"), path);
  const std::string pdf = Slurp(path);
  ASSERT_EQ(pdf.substr(0, 5), "%PDF-");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(pdf, m, std::regex(R"(/MediaBox \[ *0 +0 +([\d.]+) +([\d.]+) *\])")));
  EXPECT_NEAR(std::stod(m[1]), 210 / 25.4 * 72, 0.001);
  EXPECT_NEAR(std::stod(m[2]), 297 / 25.4 * 72, 0.001);
}

TEST_F(BoardPrint, RefusesWhatCannotBePrintedRight) {
  Board kalibr = ReadBoard(kBoards + "a4.yaml");
  kalibr.border_bits = 2;
  EXPECT_THROW(PrintBoard(kalibr, (dir_ / "k.svg").string()), std::invalid_argument);
  const Board a4 = ReadBoard(kBoards + "a4.yaml");
  EXPECT_THROW(PrintBoard(a4, (dir_ / "a4.jpg").string()), std::invalid_argument);
  EXPECT_THROW(PrintBoard(a4, (dir_ / "a4.png").string(), {"", 5}), std::invalid_argument);
  EXPECT_THROW(PrintBoard(ReadBoard(kBoards + "a2.yaml"), (dir_ / "a2.svg").string(), {"a4", 300}),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir_ / "k.svg"));
  EXPECT_FALSE(fs::exists(dir_ / "a2.svg"));
}

TEST(BoardPrintOptions, CheckNamesTheFieldTheValueAndTheRule) {
  using test_util::InvalidArgumentMessage;
  EXPECT_NO_THROW(BoardPrintOptions{}.Check());
  EXPECT_NO_THROW((BoardPrintOptions{"", 10}).Check());
  EXPECT_NO_THROW((BoardPrintOptions{"", 1200}).Check());
  EXPECT_EQ(InvalidArgumentMessage([] {
              BoardPrintOptions{"", 9.5}.Check();
            }),
            "BoardPrintOptions::dpi = 9.5: must be 10 to 1200");
  EXPECT_EQ(InvalidArgumentMessage([] {
              BoardPrintOptions{"", 1201}.Check();
            }),
            "BoardPrintOptions::dpi = 1201: must be 10 to 1200");
  EXPECT_EQ(InvalidArgumentMessage([] {
              BoardPrintOptions{"", std::nan("")}.Check();
            }),
            "BoardPrintOptions::dpi = nan: must be 10 to 1200");
}

TEST_F(BoardPrint, PrintBoardChecksItsOptionsFirst) {
  const std::string path = (dir_ / "a4.jpg").string();
  EXPECT_EQ(test_util::InvalidArgumentMessage([&] {
              PrintBoard(ReadBoard(kBoards + "a4.yaml"), path, {"", 5});
            }),
            "BoardPrintOptions::dpi = 5: must be 10 to 1200");
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(BoardPrint, Command) {
  const fs::path out = dir_ / "board.pdf";
  auto r = Hanimcap("board --board " + kBoards + "a4.yaml --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("a4 portrait, 20 tags tag36h11 300-319 of 38 mm"), std::string::npos) << r.output;
  EXPECT_EQ(Slurp(out).substr(0, 5), "%PDF-");

  const fs::path bad = dir_ / "bad.yaml";
  std::ofstream(bad) << "format: hanimcap-board\nversion: 1\nrows: 5\ncols: 4\ntag_size_m: 38\nspacing: 0.3\n";
  r = Hanimcap("board --board " + bad.string() + " --out " + (dir_ / "bad.svg").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(bad.string() + ":5: tag_size_m: expected metres"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "bad.svg"));

  const fs::path kalibr = dir_ / "aprilgrid.yaml";
  std::ofstream(kalibr) << "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n";
  r = Hanimcap("board --board " + kalibr.string() + " --out " + (dir_ / "k.svg").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("border_bits 2 (Kalibr's printed AprilGrid"), std::string::npos) << r.output;

  r = Hanimcap("board --board " + kBoards + "a3.yaml --paper a4 --out " + (dir_ / "a3.svg").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("does not fit on A4"), std::string::npos) << r.output;

  EXPECT_EQ(Hanimcap("board --board " + kBoards + "a4.yaml --out " + (dir_ / "a4.jpg").string()).exit_code, 2);
  EXPECT_EQ(Hanimcap("board --board " + kBoards + "a4.yaml --out " + (dir_ / "a4.png").string() + " --dpi 5").exit_code,
            2);
  EXPECT_EQ(Hanimcap("board --out " + (dir_ / "a4.png").string()).exit_code, 2);
}

}  // namespace
}  // namespace hanimcap::calib
