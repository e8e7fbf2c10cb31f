// AprilGrid boards: Kalibr's geometry, board.yaml and Kalibr's aprilgrid.yaml, exact round trips,
// and one clear message (file, line, field) per kind of bad input.
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "calib/board.h"
#include "calib/board_print.h"

namespace hanimcap::calib {
namespace {

const std::string kBoards = std::string(HANIMCAP_SOURCE_DIR) + "/calib/boards/";

Board SmallBoard() {
  Board b;
  b.rows = 2;
  b.cols = 3;
  b.tag_size = 0.05;
  b.spacing = 0.3;
  b.first_id = 10;
  return b;
}

TEST(Board, CornersFollowKalibrsFormulaInApriltagsOrder) {
  const Board b = SmallBoard();
  for (int id = 10; id < 16; ++id) {
    int row = -1, col = -1;
    TagPosition(b, id, &row, &col);
    EXPECT_EQ(row * 3 + col, id - 10);
    const auto corners = TagCorners(b, id);
    // Kalibr: corner column k (two per tag) is at floor(k / 2) (1 + spacing) size + (k % 2) size.
    const auto kalibr = [&](int k) { return (k / 2) * (1 + b.spacing) * b.tag_size + (k % 2) * b.tag_size; };
    const double left = kalibr(2 * col), right = kalibr(2 * col + 1);
    const double bottom = kalibr(2 * row), top = kalibr(2 * row + 1);
    // p0 bottom-left, p1 bottom-right, p2 top-right, p3 top-left as printed (y up).
    EXPECT_EQ(corners[0], Eigen::Vector3d(left, bottom, 0)) << id;
    EXPECT_EQ(corners[1], Eigen::Vector3d(right, bottom, 0)) << id;
    EXPECT_EQ(corners[2], Eigen::Vector3d(right, top, 0)) << id;
    EXPECT_EQ(corners[3], Eigen::Vector3d(left, top, 0)) << id;
  }
  int row, col;
  TagPosition(b, 14, &row, &col);
  EXPECT_EQ(row, 1);
  EXPECT_EQ(col, 1);
  EXPECT_DOUBLE_EQ(TagCorners(b, 14)[0].x(), 0.065);  // 1.3 * 0.05
  EXPECT_DOUBLE_EQ(TagCorners(b, 14)[0].y(), 0.065);
  EXPECT_TRUE(TagCorners(b, 10)[0].isZero());  // the origin is the first tag's outer corner
  EXPECT_THROW(TagCorners(b, 9), std::out_of_range);
  EXPECT_THROW(TagCorners(b, 16), std::out_of_range);
  const Eigen::Vector2d extent = BoardExtent(b);
  EXPECT_DOUBLE_EQ(extent.x(), 3 * 0.05 + 2 * 0.015);
  EXPECT_DOUBLE_EQ(extent.y(), 2 * 0.05 + 1 * 0.015);
  EXPECT_DOUBLE_EQ(TagCorners(b, 15)[2].x(), extent.x());
  EXPECT_DOUBLE_EQ(TagCorners(b, 15)[2].y(), extent.y());
}

TEST(Board, RoundTripIsExact) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int i = 0; i < 50; ++i) {
    Board b;
    b.rows = 1 + static_cast<int>(8 * unit(rng));
    b.cols = 1 + static_cast<int>(8 * unit(rng));
    b.tag_size = 0.01 + 0.2 * unit(rng);  // random doubles, not round ones
    b.spacing = 0.25 + unit(rng);
    b.first_id = static_cast<int>(400 * unit(rng));
    b.border_bits = i % 5 == 0 ? 2 : 1;
    if (i % 2) b.paper = "a3";
    const std::string text = BoardToYaml(b);
    const Board back = ParseBoard(text);
    EXPECT_EQ(back, b) << text;
    EXPECT_EQ(BoardToYaml(back), text);
  }
}

TEST(Board, ShippedBoardsFitTheirPaper) {
  for (const char* name : {"a4", "a3", "a2"}) {
    const Board b = ReadBoard(kBoards + name + ".yaml");
    EXPECT_EQ(b.family, "tag36h11");
    EXPECT_EQ(b.border_bits, 1);
    EXPECT_EQ(b.paper, name);
    const BoardPage page = LayOutBoard(b);
    EXPECT_EQ(page.paper, name);
    EXPECT_FALSE(page.landscape);  // the grids are taller than wide
    // The ids stay clear of the default marker set (0-56) and of each other.
    EXPECT_GE(b.first_id, 300);
  }
  const Board a4 = ReadBoard(kBoards + "a4.yaml"), a3 = ReadBoard(kBoards + "a3.yaml"),
              a2 = ReadBoard(kBoards + "a2.yaml");
  EXPECT_LT(a4.first_id + NumTags(a4), a3.first_id + 1);
  EXPECT_LT(a3.first_id + NumTags(a3), a2.first_id + 1);
  EXPECT_EQ(LayOutBoard(a4).width_mm, 210);
  try {
    LayOutBoard(a3, "a4");
    ADD_FAILURE() << "an A3 board laid out on A4";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit on A4"), std::string::npos) << e.what();
  }
  // Without a paper, the smallest A size that fits.
  Board any = a3;
  any.paper.clear();
  EXPECT_EQ(LayOutBoard(any).paper, "a3");
}

TEST(Board, ReadsKalibrsAprilgridWithItsTwoBitBorder) {
  const Board b = ParseBoard(
      "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n"
      "codeOffset: 36\n",
      "aprilgrid.yaml");
  EXPECT_EQ(b.family, "tag36h11");
  EXPECT_EQ(b.rows, 6);
  EXPECT_EQ(b.cols, 6);
  EXPECT_EQ(b.tag_size, 0.088);
  EXPECT_EQ(b.spacing, 0.3);
  EXPECT_EQ(b.first_id, 36);
  EXPECT_EQ(b.border_bits, 2);
  try {
    CheckDecodable(b);
    ADD_FAILURE() << "a Kalibr board passed as decodable";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("Kalibr"), std::string::npos) << what;
    EXPECT_NE(what.find("border_bits: 1"), std::string::npos) << what;
  }
  EXPECT_EQ(ParseBoard("target_type: aprilgrid\ntagCols: 2\ntagRows: 3\ntagSize: 0.05\ntagSpacing: 0.25\n").first_id,
            0);
  // Converted to the project's format, it keeps its geometry and its border.
  EXPECT_EQ(ParseBoard(BoardToYaml(b)), b);
  EXPECT_NO_THROW(CheckDecodable(SmallBoard()));
}

void ExpectError(const std::string& yaml, const std::string& field, int line, const std::string& message) {
  try {
    ParseBoard(yaml, "board.yaml");
    ADD_FAILURE() << "no error for:\n" << yaml;
  } catch (const util::FormatError& e) {
    EXPECT_EQ(e.source(), "board.yaml");
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

const std::string kGood =
    "format: hanimcap-board\nversion: 1\nfamily: tag36h11\nrows: 5\ncols: 4\ntag_size_m: 0.038\nspacing: 0.3\n"
    "first_id: 300\nborder_bits: 1\n";

std::string Edited(const std::string& from, const std::string& to) {
  std::string text = kGood;
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(Board, BadFilesSayWhereAndWhat) {
  ASSERT_NO_THROW(ParseBoard(kGood));
  ExpectError(Edited("rows: 5\n", ""), "rows", 1, "missing");
  ExpectError(Edited("rows: 5", "rows: five"), "rows", 4, "expected an integer");
  ExpectError(Edited("cols: 4", "cols: 0"), "cols", 5, "expected 1 to 587 columns");
  ExpectError(Edited("tag_size_m: 0.038", "tag_size_m: 38"), "tag_size_m", 6, "expected metres");
  ExpectError(Edited("tag_size_m: 0.038", "tag_size_m: -0.038"), "tag_size_m", 6, "positive");
  ExpectError(Edited("spacing: 0.3", "spacing: 0.2"), "spacing", 7, "expected at least 0.25");
  ExpectError(Edited("first_id: 300", "first_id: 570"), "first_id", 8, "need ids 570-589, but tag36h11 has ids 0-586");
  ExpectError(Edited("border_bits: 1", "border_bits: 3"), "border_bits", 9, "expected 1");
  ExpectError(Edited("tag36h11", "tag25h9"), "family", 3, "unknown family 'tag25h9'");
  ExpectError(Edited("border_bits: 1", "border_bits: 1\nsize: 3"), "size", 10, "unknown key");
  ExpectError(Edited("border_bits: 1", "border_bits: 1\npaper: a5"), "paper", 10, "unknown paper");
  ExpectError(Edited("version: 1", "version: 2"), "version", 2, "not supported");
  ExpectError("rows: [\n", "", 2, "malformed YAML");
  // tagStandard41h12 puts data cells outside its black ring: its images need more room.
  ExpectError(Edited("tag36h11", "tagStandard41h12"), "spacing", 7, "expected at least 0.8");
  // Kalibr's keys.
  const std::string kalibr = "target_type: aprilgrid\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n";
  ExpectError("target_type: checkerboard\ntargetCols: 6\n", "targetCols", 2, "unknown key");
  ExpectError("target_type: checkerboard\n", "target_type", 1, "AprilGrid targets only");
  ExpectError(kalibr + "tagFamily: t36h11\n", "tagFamily", 6, "unknown key");
  ExpectError("target_type: aprilgrid\ntagCols: 6\ntagSize: 0.088\ntagSpacing: 0.3\n", "tagRows", 1, "missing");
  ExpectError(kalibr + "codeOffset: 560\n", "codeOffset", 6, "but tag36h11 has ids 0-586");
}

}  // namespace
}  // namespace hanimcap::calib
