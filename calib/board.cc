#include "calib/board.h"

#include <apriltag/apriltag.h>

#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "capture/apriltag_family.h"
#include "util/text_file.h"
#include "util/yaml_reader.h"

namespace hanimcap::calib {

int NumTags(const Board& board) { return board.rows * board.cols; }

bool HasTag(const Board& board, int id) { return id >= board.first_id && id - board.first_id < NumTags(board); }

void TagPosition(const Board& board, int id, int* row, int* col) {
  if (!HasTag(board, id)) {
    throw std::out_of_range("tag " + std::to_string(id) + " is not on the board (ids " +
                            std::to_string(board.first_id) + "-" + std::to_string(board.first_id + NumTags(board) - 1) +
                            ")");
  }
  *row = (id - board.first_id) / board.cols;
  *col = (id - board.first_id) % board.cols;
}

std::array<Eigen::Vector3d, 4> TagCorners(const Board& board, int id) {
  int row = 0, col = 0;
  TagPosition(board, id, &row, &col);
  // Kalibr's formula, term for term, so that both give the same doubles.
  const double pitch = (1 + board.spacing) * board.tag_size;
  const double left = col * pitch, right = left + board.tag_size;
  const double bottom = row * pitch, top = bottom + board.tag_size;
  return {Eigen::Vector3d(left, bottom, 0), Eigen::Vector3d(right, bottom, 0), Eigen::Vector3d(right, top, 0),
          Eigen::Vector3d(left, top, 0)};
}

Eigen::Vector2d BoardExtent(const Board& board) {
  const double gap = board.spacing * board.tag_size;
  return {board.cols * board.tag_size + (board.cols - 1) * gap, board.rows * board.tag_size + (board.rows - 1) * gap};
}

void CheckDecodable(const Board& board) {
  if (board.border_bits == 1) return;
  throw std::invalid_argument(
      "border_bits " + std::to_string(board.border_bits) +
      " (Kalibr's printed AprilGrid, a 2-cell black border) does not decode with apriltag 3.3, which hanimcap "
      "detects with. Print the board with `hanimcap board` from a board file with border_bits: 1 and the same "
      "rows, cols, tag_size_m and spacing: every corner stays where it is");
}

bool PaperSize(std::string_view name, double* width_mm, double* height_mm) {
  struct Paper {
    const char* name;
    double width, height;
  };
  static constexpr Paper kPapers[] = {{"a4", 210, 297}, {"a3", 297, 420},  {"a2", 420, 594},
                                      {"a1", 594, 841}, {"a0", 841, 1189}, {"letter", 215.9, 279.4}};
  for (const Paper& p : kPapers) {
    if (name == p.name) {
      *width_mm = p.width;
      *height_mm = p.height;
      return true;
    }
  }
  return false;
}

namespace {

using util::Describe;

constexpr const char* kFormatName = "hanimcap-board";
constexpr int kFormatVersion = 1;

// Where each value came from, so that a check across fields points at the right line.
struct Source {
  YAML::Node node;
  std::string field;
};

class BoardParser : public util::YamlReader {
 public:
  using util::YamlReader::YamlReader;

  Board Parse(const YAML::Node& root) const {
    if (root.IsMap() && root["target_type"]) return ParseKalibr(root);
    ExpectFormat(root, kFormatName, kFormatVersion);
    CheckKeys(
        root, "",
        {"format", "version", "family", "rows", "cols", "tag_size_m", "spacing", "first_id", "border_bits", "paper"});
    Board board;
    const auto optional = [&](const char* key) { return Source{root[key] ? root[key] : root, key}; };
    const auto required = [&](const char* key, const char* expected) {
      return Source{Required(root, "", key, expected), key};
    };
    const Source family = optional("family"), rows = required("rows", "the number of tag rows"),
                 cols = required("cols", "the number of tag columns"),
                 size = required("tag_size_m", "the edge of a tag's black square in metres"),
                 spacing = required("spacing", "the gap between tags / tag_size_m"), first_id = optional("first_id"),
                 border = optional("border_bits");
    if (root["family"]) board.family = String(family.node, family.field);
    board.rows = Integer(rows.node, rows.field);
    board.cols = Integer(cols.node, cols.field);
    board.tag_size = Number(size.node, size.field);
    board.spacing = Number(spacing.node, spacing.field);
    if (root["first_id"]) board.first_id = Integer(first_id.node, first_id.field);
    if (root["border_bits"]) board.border_bits = Integer(border.node, border.field);
    if (const YAML::Node n = root["paper"]) {
      board.paper = String(n, "paper");
      double w, h;
      if (!PaperSize(board.paper, &w, &h)) {
        Fail(n, "paper", "unknown paper " + Describe(n) + "; expected a4, a3, a2, a1, a0 or letter");
      }
    }
    Check(board, family, rows, cols, size, spacing, first_id, border);
    return board;
  }

 private:
  Board ParseKalibr(const YAML::Node& root) const {
    CheckKeys(root, "", {"target_type", "tagCols", "tagRows", "tagSize", "tagSpacing", "codeOffset"});
    const std::string type = String(root["target_type"], "target_type");
    if (type != "aprilgrid") {
      Fail(root["target_type"], "target_type",
           "hanimcap reads Kalibr's AprilGrid targets only (target_type: aprilgrid), got '" + type + "'");
    }
    const auto required = [&](const char* key, const char* expected) {
      return Source{Required(root, "", key, expected), key};
    };
    const Source rows = required("tagRows", "the number of tag rows"),
                 cols = required("tagCols", "the number of tag columns"),
                 size = required("tagSize", "the edge of a tag's black square in metres"),
                 spacing = required("tagSpacing", "the gap between tags / tagSize"),
                 first_id{root["codeOffset"] ? root["codeOffset"] : root, "codeOffset"};
    Board board;
    board.border_bits = 2;  // what Kalibr prints; CheckDecodable explains
    board.rows = Integer(rows.node, rows.field);
    board.cols = Integer(cols.node, cols.field);
    board.tag_size = Number(size.node, size.field);
    board.spacing = Number(spacing.node, spacing.field);
    if (root["codeOffset"]) board.first_id = Integer(first_id.node, first_id.field);
    const Source implied{root, "target_type"};
    Check(board, implied, rows, cols, size, spacing, first_id, implied);
    return board;
  }

  void Check(const Board& board, const Source& family, const Source& rows, const Source& cols, const Source& size,
             const Source& spacing, const Source& first_id, const Source& border) const {
    if (!capture::IsDetectableFamily(board.family)) {
      Fail(family.node, family.field,
           "unknown family '" + board.family + "'; boards use " + capture::DetectableFamilyNames());
    }
    const apriltag_family_t& fam = capture::SharedApriltagFamily(board.family);
    const int ncodes = static_cast<int>(fam.ncodes);
    if (board.rows < 1 || board.rows > ncodes)
      Fail(rows.node, rows.field, "expected 1 to " + std::to_string(ncodes) + " rows");
    if (board.cols < 1 || board.cols > ncodes)
      Fail(cols.node, cols.field, "expected 1 to " + std::to_string(ncodes) + " columns");
    if (!(board.tag_size > 0))
      Fail(size.node, size.field, "expected a positive size in metres, got " + Describe(size.node));
    if (board.tag_size > 1) {
      Fail(size.node, size.field, "expected metres (0.038 for 38 mm), got " + Describe(size.node) + " (over 1 m)");
    }
    if (board.border_bits != 1 && board.border_bits != 2) {
      Fail(border.node, border.field,
           "expected 1 (apriltag's standard tags) or 2 (Kalibr's printout), got " + std::to_string(board.border_bits));
    }
    if (board.border_bits == 2 && fam.reversed_border) {
      Fail(border.node, border.field, board.family + " has no 2-bit border variant; expected 1");
    }
    // The tags' images (black square and the family's white border) must not overlap.
    const int black_cells = fam.width_at_border + 2 * (board.border_bits - 1);
    const int white_cells = fam.total_width - fam.width_at_border;  // both sides together
    const double min_spacing = static_cast<double>(white_cells) / black_cells;
    if (!(board.spacing >= min_spacing)) {
      Fail(spacing.node, spacing.field,
           "the gap must hold the white borders of both neighbouring tags (" + std::to_string(white_cells) +
               " cells of " + std::to_string(black_cells) + " per tag): expected at least " +
               util::FormatNumber(min_spacing) + ", got " + Describe(spacing.node));
    }
    if (board.first_id < 0 || board.first_id > ncodes - board.rows * board.cols) {
      Fail(first_id.node, first_id.field,
           "the board's " + std::to_string(board.rows * board.cols) + " tags need ids " +
               std::to_string(board.first_id) + "-" + std::to_string(board.first_id + board.rows * board.cols - 1) +
               ", but " + board.family + " has ids 0-" + std::to_string(ncodes - 1));
    }
  }
};

}  // namespace

Board ParseBoard(const std::string& yaml, const std::string& source_name) {
  const YAML::Node root = util::LoadYaml(yaml, source_name);
  try {
    return BoardParser(source_name).Parse(root);
  } catch (const YAML::Exception& e) {  // not expected: the parser checks types before it converts
    throw util::FormatError(source_name, util::LineOf(root), e.msg);
  }
}

Board ReadBoard(const std::string& path) { return ParseBoard(util::ReadTextFile(path), path); }

std::string BoardToYaml(const Board& board) {
  std::ostringstream out;
  out << "# hanimcap AprilGrid board (docs/CALIBRATION.md). Board frame: x right, y up as printed, origin\n"
         "# at the outer corner of the first tag (bottom-left); ids increase along x, then y.\n";
  out << "format: " << kFormatName << "\n";
  out << "version: " << kFormatVersion << "\n";
  out << "family: " << util::QuoteYaml(board.family) << "\n";
  out << "rows: " << board.rows << "\n";
  out << "cols: " << board.cols << "\n";
  out << "tag_size_m: " << util::FormatNumber(board.tag_size) << "\n";
  out << "spacing: " << util::FormatNumber(board.spacing) << "\n";
  out << "first_id: " << board.first_id << "\n";
  out << "border_bits: " << board.border_bits << "\n";
  if (!board.paper.empty()) out << "paper: " << util::QuoteYaml(board.paper) << "\n";
  const std::string text = out.str();
  ParseBoard(text, "(board being written)");  // what is written must read back
  return text;
}

void WriteBoard(const Board& board, const std::string& path) {
  util::WriteTextFileAtomically(path, BoardToYaml(board));
}

}  // namespace hanimcap::calib
