#include "report/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "util/xml.h"

namespace hanimcap::report::svg {

const char* const kReportStyle = R"(
body { font-family: system-ui, sans-serif; margin: 24px auto; max-width: 1280px; color: #222; }
h1 { font-size: 1.5em; } h2 { border-bottom: 2px solid #ccc; padding-bottom: 4px; margin-top: 36px; }
h3 { margin: 10px 0 6px; font-size: 1.05em; }
table { border-collapse: collapse; margin: 6px 0 12px; })"
                                 R"( td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
th { background: #f2f2f2; } td:first-child { text-align: left; }
table.grid td { width: 80px; height: 28px; text-align: center; }
.good { background: #e4f4e4; } .warn { background: #fdebd0; } .bad { color: #d33a2c; } .badrow td { color: #d33a2c; }
.goodbox, .warnbox, .badbox { padding: 8px 12px; border-radius: 4px; margin: 8px 0; }
.goodbox { background: #e4f4e4; } .warnbox { background: #fdebd0; } .badbox { background: #f8d7d3; }
.warnbox ul, .badbox ul { margin: 4px 0; }
.row { display: flex; flex-wrap: wrap; gap: 24px; align-items: flex-start; }
figure { margin: 0; } figcaption { font-size: 0.85em; color: #555; max-width: 640px; }
img { max-width: 640px; border: 1px solid #ccc; }
.note { font-size: 0.85em; color: #555; max-width: 520px; }
svg text.tick { font-size: 11px; fill: #555; } svg text.axis { font-size: 12px; fill: #333; }
svg text.label { font-size: 13px; fill: #1b4fa0; font-weight: 600; }
svg.topview { border: 1px solid #ccc; background: #fcfcfc; }
)";

double NiceStep(double max, int ticks) {
  const double raw = max / ticks;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * decade >= raw) return m * decade;
  return 10 * decade;
}

std::string Number(double v) { return fmt::format("{:g}", std::abs(v) < 1e-12 ? 0.0 : v); }

namespace {

// The plot area inside a chart of w x h: margins for the y ticks (left), the x labels and title
// (bottom) and the reference label or legend (top).
struct Frame {
  double w, h, left = 52, bottom = 36, top = 22, right = 10;
  double plot_w() const { return w - left - right; }
  double plot_h() const { return h - top - bottom; }
};

// Horizontal grid lines with their values, from lo to hi (multiples of step).
template <typename YOf>
void YGrid(std::ostringstream& s, const Frame& f, double lo, double hi, double step, YOf y_of) {
  for (double v = lo; v <= hi + step / 2; v += step) {
    s << fmt::format(R"(<line x1="{}" y1="{:.1f}" x2="{}" y2="{:.1f}" stroke="#ddd"/>)", f.left, y_of(v), f.w - f.right,
                     y_of(v));
    s << fmt::format(R"(<text x="{}" y="{:.1f}" text-anchor="end" class="tick">{}</text>)", f.left - 4, y_of(v) + 4,
                     Number(v));
  }
}

// The x axis line and both axis titles; closes the chart.
void Axes(std::ostringstream& s, const Frame& f, const std::string& x_title, const std::string& y_title) {
  const double bottom = f.top + f.plot_h();
  s << fmt::format(R"(<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#333"/>)", f.left, bottom, f.w - f.right, bottom);
  s << fmt::format(R"(<text x="{}" y="{}" text-anchor="middle" class="axis">{}</text>)", f.left + f.plot_w() / 2,
                   f.h - 4, util::EscapeXml(x_title));
  s << fmt::format(R"~(<text x="12" y="{}" text-anchor="middle" class="axis" transform="rotate(-90 12 {})">{}</text>)~",
                   f.top + f.plot_h() / 2, f.top + f.plot_h() / 2, util::EscapeXml(y_title));
  s << "</svg>";
}

std::string Open(const Frame& f) {
  return fmt::format(R"(<svg class="chart" viewBox="0 0 {} {}" width="{}" height="{}">)", f.w, f.h, f.w, f.h);
}

}  // namespace

std::string BarChart(const std::vector<Bar>& bars, const std::vector<std::pair<int, std::string>>& x_labels,
                     bool labels_at_left_edges, const std::string& x_title, const std::string& y_title,
                     double reference, const std::string& reference_label) {
  const Frame f{560, 210};
  double max = reference;
  for (const Bar& b : bars) max = std::max(max, b.value);
  if (!(max > 0)) max = 1;
  const double step = NiceStep(max, 4);
  max = std::ceil(max / step) * step;
  const double bar_w = f.plot_w() / std::max<size_t>(1, bars.size());
  auto y_of = [&](double v) { return f.top + f.plot_h() * (1 - v / max); };
  std::ostringstream s;
  s << Open(f);
  YGrid(s, f, 0, max, step, y_of);
  for (size_t i = 0; i < bars.size(); ++i) {
    const double x = f.left + i * bar_w, y = y_of(bars[i].value);
    s << fmt::format(R"(<rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}" fill="{}"><title>{}</title></rect>)",
                     x + 0.1 * bar_w, y, std::max(0.8 * bar_w, 1.0), f.top + f.plot_h() - y, bars[i].colour,
                     util::EscapeXml(bars[i].tooltip));
  }
  for (const auto& [i, label] : x_labels)
    s << fmt::format(R"(<text x="{:.1f}" y="{}" text-anchor="middle" class="tick">{}</text>)",
                     f.left + (i + (labels_at_left_edges ? 0 : 0.5)) * bar_w, f.top + f.plot_h() + 14,
                     util::EscapeXml(label));
  if (reference > 0) {
    s << fmt::format(R"(<line x1="{}" y1="{:.1f}" x2="{}" y2="{:.1f}" stroke="#333" stroke-dasharray="5,3"/>)", f.left,
                     y_of(reference), f.w - f.right, y_of(reference));
    s << fmt::format(R"(<text x="{}" y="{}" text-anchor="end" class="tick">- - - {}</text>)", f.w - f.right, f.top - 6,
                     util::EscapeXml(reference_label));
  }
  Axes(s, f, x_title, y_title);
  return s.str();
}

std::string LineChart(const std::vector<Series>& series, const std::vector<Span>& spans, const std::string& x_title,
                      const std::string& y_title, bool from_zero) {
  const Frame f{860, 220};
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double x0 = kInf, x1 = -kInf, lo = from_zero ? 0 : kInf, hi = from_zero ? 0 : -kInf;
  for (const Series& ser : series)
    for (size_t i = 0; i < ser.x.size(); ++i) {
      x0 = std::min(x0, ser.x[i]), x1 = std::max(x1, ser.x[i]);
      if (std::isfinite(ser.y[i])) lo = std::min(lo, ser.y[i]), hi = std::max(hi, ser.y[i]);
    }
  if (!(x1 > x0)) x0 = std::isfinite(x0) ? x0 : 0, x1 = x0 + 1;
  if (!(hi >= lo)) lo = 0, hi = 1;  // no finite value
  if (hi - lo < 1e-9) lo -= 0.5 + std::abs(lo) * 0.1, hi += 0.5 + std::abs(hi) * 0.1;
  const double step = NiceStep(hi - lo, 4);
  lo = std::floor(lo / step) * step;
  hi = std::ceil(hi / step) * step;
  auto x_of = [&](double x) { return f.left + f.plot_w() * (x - x0) / (x1 - x0); };
  auto y_of = [&](double y) { return f.top + f.plot_h() * (1 - (y - lo) / (hi - lo)); };

  std::ostringstream s;
  s << Open(f);
  for (const Span& sp : spans) {
    const double a = x_of(std::clamp(sp.x0, x0, x1)), b = x_of(std::clamp(sp.x1, x0, x1));
    s << fmt::format(
        R"(<rect x="{:.1f}" y="{}" width="{:.1f}" height="{}" fill="{}" fill-opacity="0.3"><title>{}</title></rect>)",
        a, f.top, std::max(b - a, 1.0), f.plot_h(), sp.colour, util::EscapeXml(sp.tooltip));
  }
  YGrid(s, f, lo, hi, step, y_of);
  const double x_step = NiceStep(x1 - x0, 8);
  for (double x = std::ceil(x0 / x_step) * x_step; x <= x1 + x_step * 1e-6; x += x_step)
    s << fmt::format(R"(<text x="{:.1f}" y="{}" text-anchor="middle" class="tick">{}</text>)", x_of(x),
                     f.top + f.plot_h() + 14, Number(x));
  for (const Series& ser : series) {
    // One polyline per run of finite values; a run of one point is a dot.
    std::vector<std::pair<double, double>> run;
    auto close_run = [&] {
      if (run.size() == 1) {
        s << fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="2" fill="{}"/>)", run[0].first, run[0].second,
                         ser.colour);
      } else if (run.size() > 1) {
        s << fmt::format(R"(<polyline fill="none" stroke="{}" stroke-width="1.5" points=")", ser.colour);
        for (size_t i = 0; i < run.size(); ++i)
          s << fmt::format("{}{:.1f},{:.1f}", i ? " " : "", run[i].first, run[i].second);
        s << fmt::format(R"("><title>{}</title></polyline>)", util::EscapeXml(ser.label));
      }
      run.clear();
    };
    for (size_t i = 0; i < ser.x.size(); ++i) {
      if (std::isfinite(ser.y[i]))
        run.emplace_back(x_of(ser.x[i]), y_of(ser.y[i]));
      else
        close_run();
    }
    close_run();
  }
  if (series.size() > 1) {
    double x = f.left + 8;
    for (const Series& ser : series) {
      s << fmt::format(R"(<line x1="{:.1f}" y1="{}" x2="{:.1f}" y2="{}" stroke="{}" stroke-width="3"/>)", x, f.top - 10,
                       x + 18, f.top - 10, ser.colour);
      s << fmt::format(R"(<text x="{:.1f}" y="{}" class="tick">{}</text>)", x + 22, f.top - 6,
                       util::EscapeXml(ser.label));
      x += 40 + 6.5 * ser.label.size();
    }
  }
  Axes(s, f, x_title, y_title);
  return s.str();
}

}  // namespace hanimcap::report::svg
