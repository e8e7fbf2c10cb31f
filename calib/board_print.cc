#include "calib/board_print.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

#include "capture/apriltag_family.h"
#include "util/option_check.h"
#include "util/text_file.h"

namespace hanimcap::calib {
namespace {

constexpr double kMarginMm = 10;  // white paper around everything: printers do not print the edge
constexpr double kRulerMm = 100;
constexpr double kFontMm = 3.5;       // the parameter lines
constexpr double kLabelFontMm = 2.5;  // the ruler's numbers
// From the grid's bottom edge down: the white gap (beyond the tags' own white border), two text
// lines, the ruler's longest tick, its baseline and its labels.
constexpr double kGapMm = 5;
constexpr double kLine1Mm = 3.5, kLine2Mm = 5, kRulerTopMm = 3, kTickMm = 5, kLabelsMm = 4;
constexpr double kBandMm = kGapMm + kLine1Mm + kLine2Mm + kRulerTopMm + kTickMm + kLabelsMm;
constexpr double kMmPerInch = 25.4;

const apriltag_family_t& Family(const Board& board) {
  if (!capture::IsDetectableFamily(board.family)) {
    throw std::invalid_argument("unknown tag family '" + board.family + "'; boards use " +
                                capture::DetectableFamilyNames());
  }
  return capture::SharedApriltagFamily(board.family);
}

// The width of a tag image's white border beyond the black square, mm.
double WhiteBorderMm(const Board& board) {
  const apriltag_family_t& family = Family(board);
  return 1000 * board.tag_size * (family.total_width - family.width_at_border) / (2.0 * family.width_at_border);
}

bool TryLayOut(const Board& board, const std::string& paper, bool landscape, BoardPage* page) {
  double w = 0, h = 0;
  if (!PaperSize(paper, &w, &h))
    throw std::invalid_argument("unknown paper '" + paper + "'; expected a4, a3, a2, a1, a0 or letter");
  if (landscape) std::swap(w, h);
  const Eigen::Vector2d grid = 1000 * BoardExtent(board);
  const double white = WhiteBorderMm(board);
  const double side = std::max(kMarginMm, white);     // the tags' white border must be on the paper
  const double block_h = grid.y() + white + kBandMm;  // grid, its white border, text and ruler
  if (grid.x() + 2 * side > w || std::max(grid.x(), kRulerMm) + 2 * kMarginMm > w || block_h + side + kMarginMm > h) {
    return false;
  }
  page->paper = paper;
  page->landscape = landscape;
  page->width_mm = w;
  page->height_mm = h;
  const double top = side + (h - side - kMarginMm - block_h) / 2;  // the block centred in the free height
  page->origin_mm = {(w - grid.x()) / 2, top + grid.y()};
  const double left = std::min(page->origin_mm.x(), (w - kRulerMm) / 2);  // text and ruler, left-aligned
  const double text_y = page->origin_mm.y() + white + kGapMm + kLine1Mm;
  page->text_mm = {left, text_y};
  page->ruler_mm = {left, text_y + kLine2Mm + kRulerTopMm + kTickMm};
  return true;
}

std::string PaperLabel(const std::string& paper) {
  std::string label = paper;
  if (label.size() == 2 && label[0] == 'a') label[0] = 'A';
  return label;
}

std::string G(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

std::string Mm(double metres) { return G(1000 * metres); }

void DrawTags(cairo_t* cr, const Board& board, const BoardPage& page) {
  const apriltag_family_t& family = Family(board);
  const int cells = family.total_width;
  const int offset = (family.total_width - family.width_at_border) / 2;  // white cells before the black square
  const double cell = 1000 * board.tag_size / family.width_at_border;
  std::vector<double> xs(cells + 1), ys(cells + 1);
  cairo_set_source_rgb(cr, 0, 0, 0);
  for (int id = board.first_id; id < board.first_id + NumTags(board); ++id) {
    std::unique_ptr<image_u8_t, void (*)(image_u8_t*)> image(
        apriltag_to_image(const_cast<apriltag_family_t*>(&family), id), image_u8_destroy);
    // The image's row 0 is the tag's top as printed; the black square's top-left is corner p3.
    const Eigen::Vector2d top_left = BoardToPage(page, TagCorners(board, id)[3]);
    for (int k = 0; k <= cells; ++k) {
      xs[k] = top_left.x() + (k - offset) * cell;
      ys[k] = top_left.y() + (k - offset) * cell;
    }
    // One path per tag, each black cell a rectangle on the shared edges xs, ys: filled at once
    // (nonzero winding), neighbouring cells leave no hairline seam in a viewer.
    for (int r = 0; r < cells; ++r) {
      for (int c = 0; c < cells; ++c) {
        if (image->buf[r * image->stride + c] >= 128) continue;
        cairo_move_to(cr, xs[c], ys[r]);
        cairo_line_to(cr, xs[c + 1], ys[r]);
        cairo_line_to(cr, xs[c + 1], ys[r + 1]);
        cairo_line_to(cr, xs[c], ys[r + 1]);
        cairo_close_path(cr);
      }
    }
    cairo_fill(cr);
  }
}

void DrawTextAndRuler(cairo_t* cr, const Board& board, const BoardPage& page) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  const int last_id = board.first_id + NumTags(board) - 1;
  const std::string line1 = "hanimcap AprilGrid " + board.family + ", " + std::to_string(board.rows) + " rows x " +
                            std::to_string(board.cols) + " cols, tag (black square) " + Mm(board.tag_size) +
                            " mm, spacing " + G(board.spacing) + " (gap " + Mm(board.spacing * board.tag_size) +
                            " mm), ids " + std::to_string(board.first_id) + "-" + std::to_string(last_id) + ", " +
                            PaperLabel(page.paper) + (page.landscape ? " landscape" : "");
  const std::string line2 = "Print at 100 % (actual size, no fit-to-page): the ruler must measure 10 cm. Tag " +
                            std::to_string(board.first_id) + " is bottom-left; ids run right, then up.";
  cairo_set_font_size(cr, kFontMm);
  cairo_move_to(cr, page.text_mm.x(), page.text_mm.y());
  cairo_show_text(cr, line1.c_str());
  cairo_move_to(cr, page.text_mm.x(), page.text_mm.y() + kLine2Mm);
  cairo_show_text(cr, line2.c_str());

  const double x0 = page.ruler_mm.x(), y0 = page.ruler_mm.y();
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_set_line_width(cr, 0.15);
  for (int mm = 0; mm <= kRulerMm; ++mm) {
    const double length = mm % 10 == 0 ? kTickMm : mm % 5 == 0 ? 3 : 1.5;
    cairo_move_to(cr, x0 + mm, y0);
    cairo_line_to(cr, x0 + mm, y0 - length);
  }
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x0 + kRulerMm, y0);
  cairo_stroke(cr);
  cairo_set_font_size(cr, kLabelFontMm);
  for (int cm = 0; cm <= kRulerMm / 10; ++cm) {
    const std::string label = cm == kRulerMm / 10 ? std::to_string(cm) + " cm" : std::to_string(cm);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, std::to_string(cm).c_str(), &extents);
    cairo_move_to(cr, x0 + 10 * cm - extents.x_advance / 2, y0 + 3);
    cairo_show_text(cr, label.c_str());
  }
}

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

void CheckCairo(cairo_status_t status, const std::string& path) {
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("drawing " + path + " failed: " + cairo_status_to_string(status));
  }
}

// Cairo's PNGs carry no resolution, so viewers print them at 72 or 96 dpi; a pHYs chunk right after
// IHDR (signature 8 bytes + IHDR 25) says the real one.
void InsertPngResolution(std::string* png, double dpi) {
  const uint32_t per_metre = static_cast<uint32_t>(std::lround(dpi / (kMmPerInch / 1000)));
  std::string chunk;
  const auto u32 = [&](uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) chunk += static_cast<char>((v >> shift) & 0xff);
  };
  u32(9);
  chunk += "pHYs";
  u32(per_metre);
  u32(per_metre);
  chunk += '\1';  // unit: metre
  u32(static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(chunk.data() + 4), 13)));
  png->insert(33, chunk);
}

std::string Render(const Board& board, const BoardPage& page, const std::string& format, double dpi,
                   const std::string& path) {
  std::string bytes;
  cairo_surface_t* surface = nullptr;
  double scale = 1;  // user units are mm
  if (format == "svg") {
    // Cairo writes the size as given in the unit set, so a surface of W x H "points" in mm is a
    // page of W x H mm whose user units (viewBox) are mm too.
    surface = cairo_svg_surface_create_for_stream(AppendToString, &bytes, page.width_mm, page.height_mm);
    cairo_svg_surface_set_document_unit(surface, CAIRO_SVG_UNIT_MM);
  } else if (format == "pdf") {
    scale = 72 / kMmPerInch;
    surface =
        cairo_pdf_surface_create_for_stream(AppendToString, &bytes, page.width_mm * scale, page.height_mm * scale);
  } else {
    scale = dpi / kMmPerInch;
    surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(std::lround(page.width_mm * scale)),
                                         static_cast<int>(std::lround(page.height_mm * scale)));
  }
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface_owner(surface, cairo_surface_destroy);
  CheckCairo(cairo_surface_status(surface), path);
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> cr(cairo_create(surface), cairo_destroy);
  cairo_scale(cr.get(), scale, scale);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  DrawTags(cr.get(), board, page);
  DrawTextAndRuler(cr.get(), board, page);
  CheckCairo(cairo_status(cr.get()), path);
  cr.reset();
  if (format == "png") {
    CheckCairo(cairo_surface_write_to_png_stream(surface, AppendToString, &bytes), path);
    InsertPngResolution(&bytes, dpi);
  }
  cairo_surface_finish(surface);
  CheckCairo(cairo_surface_status(surface), path);
  return bytes;
}

}  // namespace

BoardPage LayOutBoard(const Board& board, const std::string& paper) {
  const Eigen::Vector2d grid = BoardExtent(board);
  const bool landscape = grid.x() > grid.y();
  BoardPage page;
  const std::string chosen = paper.empty() ? board.paper : paper;
  if (!chosen.empty()) {
    if (TryLayOut(board, chosen, landscape, &page) || TryLayOut(board, chosen, !landscape, &page)) return page;
    const Eigen::Vector2d mm = 1000 * grid;
    char text[160];
    std::snprintf(text, sizeof text,
                  "the grid is %.1f x %.1f mm: with its white border, %g mm margins and the ruler "
                  "and text below it, it does not fit on %s",
                  mm.x(), mm.y(), kMarginMm, PaperLabel(chosen).c_str());
    throw std::invalid_argument(std::string(text) +
                                "; use a larger paper with a board file made for it (printing at "
                                "another scale would change the tag size)");
  }
  for (const char* a : {"a4", "a3", "a2", "a1", "a0"}) {
    if (TryLayOut(board, a, landscape, &page) || TryLayOut(board, a, !landscape, &page)) return page;
  }
  throw std::invalid_argument("the grid does not fit on A0; use fewer or smaller tags");
}

Eigen::Vector2d BoardToPage(const BoardPage& page, const Eigen::Vector3d& p_board) {
  return {page.origin_mm.x() + 1000 * p_board.x(), page.origin_mm.y() - 1000 * p_board.y()};
}

void BoardPrintOptions::Check() const {
  util::CheckOption(dpi >= 10 && dpi <= 1200, "BoardPrintOptions::dpi", dpi, "must be 10 to 1200");
}

void PrintBoard(const Board& board, const std::string& path, const BoardPrintOptions& options) {
  options.Check();
  CheckDecodable(board);
  const std::string format = util::Extension(path);
  if (format != "svg" && format != "pdf" && format != "png") {
    throw std::invalid_argument("cannot print a board as '" + path + "': use .svg, .pdf or .png");
  }
  const BoardPage page = LayOutBoard(board, options.paper);
  if (format == "png" && std::max(page.width_mm, page.height_mm) * options.dpi / kMmPerInch > 32767) {
    throw std::invalid_argument(PaperLabel(page.paper) + " at " + G(options.dpi) +
                                " dpi is over cairo's 32767 pixels per side; lower the dpi or print the .pdf");
  }
  const std::string bytes = Render(board, page, format, options.dpi, path);
  util::WriteTextFileAtomically(path, bytes);
}

}  // namespace hanimcap::calib
