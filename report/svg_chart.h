// Inline SVG charts and the shared page style of hanimcap's HTML reports (calibrate's, solve's):
// functions that return markup, so that each report is one page with nothing fetched.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace hanimcap::report::svg {

// What the charts and tables colour: green fine, orange look, red bad.
inline constexpr const char* kGood = "#3a9d4a";
inline constexpr const char* kWarn = "#e08a00";
inline constexpr const char* kBad = "#d33a2c";

// The reports' CSS (the contents of a <style> element).
extern const char* const kReportStyle;

// A tick step of 1, 2 or 5 times a power of ten giving about `ticks` ticks up to `max` (> 0).
double NiceStep(double max, int ticks);

// `v` as printf's %g, with -0 and rounding dust printed as 0.
std::string Number(double v);

struct Bar {
  double value = 0;
  std::string colour;
  std::string tooltip;
};

// A bar chart: bars left to right, a y axis from 0 with ticks, optionally a dashed reference line
// (e.g. the RMS; none when `reference` <= 0) and x labels at some bars, under their middles or (a
// histogram's bin edges) their left edges.
std::string BarChart(const std::vector<Bar>& bars, const std::vector<std::pair<int, std::string>>& x_labels,
                     bool labels_at_left_edges, const std::string& x_title, const std::string& y_title,
                     double reference, const std::string& reference_label);

struct Series {
  std::string label;  // in the legend
  std::string colour;
  std::vector<double> x, y;  // same size; a non-finite y breaks the line there
};

// A shaded stretch of the x axis (frames that were bridged, say), with a tooltip.
struct Span {
  double x0 = 0, x1 = 0;
  std::string colour;
  std::string tooltip;
};

// Lines over a shared x axis, the y range fitted to the data (with 0 in it when `from_zero`), the
// spans shaded behind them and a legend when there is more than one series.
std::string LineChart(const std::vector<Series>& series, const std::vector<Span>& spans, const std::string& x_title,
                      const std::string& y_title, bool from_zero);

}  // namespace hanimcap::report::svg
