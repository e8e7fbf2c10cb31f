#include "report/calibration_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "calib/camera.h"
#include "report/svg_chart.h"
#include "util/text_file.h"
#include "util/xml.h"

namespace hanimcap::report {
namespace {

constexpr double kRadToDeg = 180 / 3.14159265358979323846;

using svg::Bar;
using svg::BarChart;
using svg::kBad;
using svg::kGood;
using svg::kWarn;
using svg::NiceStep;
using svg::Number;

const char* ErrorColour(double e, double rms) { return e < 2 * rms ? kGood : e < 4 * rms ? kWarn : kBad; }

// How the inlier corners' reprojection errors are distributed; a long tail means bad corners.
std::string ResidualHistogram(const calib::IntrinsicsResult& r) {
  std::vector<double> errors;
  for (const calib::IntrinsicsViewStats& v : r.views)
    for (size_t k = 0; k < v.residuals.size(); ++k)
      if (!v.outlier[k]) errors.push_back(v.residuals[k].norm());
  if (errors.empty()) return "<p>No corners.</p>";
  const double max = std::max(*std::max_element(errors.begin(), errors.end()), 3 * r.rms_px);
  const int num_bins = 30;
  const double width = NiceStep(max, num_bins);
  std::vector<int> counts(static_cast<size_t>(std::ceil(max / width)) + 1, 0);
  for (double e : errors) ++counts[static_cast<size_t>(e / width)];
  std::vector<Bar> bars;
  std::vector<std::pair<int, std::string>> labels;
  const int label_every = std::max<int>(1, static_cast<int>(counts.size()) / 6);
  for (size_t i = 0; i < counts.size(); ++i) {
    const double lo = i * width;
    bars.push_back({double(counts[i]), ErrorColour(lo + width / 2, r.rms_px),
                    fmt::format("{:g}-{:g} px: {} corners", lo, lo + width, counts[i])});
    if (i % label_every == 0) labels.emplace_back(static_cast<int>(i), Number(lo));
  }
  return BarChart(bars, labels, /*labels_at_left_edges=*/true, "reprojection error of a corner (px)", "corners", 0, "");
}

// Each used view's RMS, in the order of the recording: a view far above the others is suspect
// (motion blur, a bent board).
std::string ViewRmsChart(const calib::IntrinsicsResult& r) {
  std::vector<const calib::IntrinsicsViewStats*> views;
  for (const calib::IntrinsicsViewStats& v : r.views) views.push_back(&v);
  std::sort(views.begin(), views.end(), [](auto* a, auto* b) { return a->seq < b->seq; });
  std::vector<Bar> bars;
  std::vector<std::pair<int, std::string>> labels;
  const int label_every = std::max<int>(1, static_cast<int>(views.size()) / 8);
  for (size_t i = 0; i < views.size(); ++i) {
    const calib::IntrinsicsViewStats& v = *views[i];
    bars.push_back({v.rms_px, ErrorColour(v.rms_px, r.rms_px),
                    fmt::format("frame seq {}: RMS {:.3f} px, {} corners, {} outliers, tilt {:.0f} deg", v.seq,
                                v.rms_px, v.num_corners, v.num_outliers, v.tilt_deg)});
    if (i % label_every == 0) labels.emplace_back(static_cast<int>(i), std::to_string(v.seq));
  }
  return BarChart(bars, labels, /*labels_at_left_edges=*/false, "used view (frame seq)", "RMS (px)", r.rms_px,
                  fmt::format("all views: {:.3f} px", r.rms_px));
}

std::string StdCell(double std, int decimals) {
  return std::isfinite(std) ? fmt::format("{:.{}f}", std, decimals) : "<b class=\"bad\">undetermined</b>";
}

std::string IntrinsicsTable(const calib::IntrinsicsResult& r) {
  const calib::Camera& c = r.camera;
  std::ostringstream s;
  s << "<table><tr><th>parameter</th><th>value</th><th>std dev (1&sigma;)</th></tr>";
  const char* names[] = {"fx (px)", "fy (px)", "cx (px)", "cy (px)"};
  for (int k = 0; k < 4; ++k)
    s << fmt::format("<tr><td>{}</td><td>{:.3f}</td><td>{}</td></tr>", names[k], c.intrinsics[k],
                     StdCell(r.intrinsics_std[k], 3));
  const bool pinhole = c.model == calib::CameraModel::kPinholeRadtan;
  const char* radtan[] = {"k1", "k2", "p1", "p2", "k3"};
  const char* fisheye[] = {"k1", "k2", "k3", "k4"};
  for (int k = 0; k < c.num_distortion(); ++k) {
    const bool fixed = r.distortion_std[k] == 0;
    s << fmt::format("<tr><td>{}</td><td>{:.6f}</td><td>{}</td></tr>", pinhole ? radtan[k] : fisheye[k],
                     c.distortion[k], fixed ? "fixed" : StdCell(r.distortion_std[k], 6));
  }
  s << "</table>";
  return s.str();
}

// The projection uncertainty at the image's centre, edges and corners, laid out as in the image.
std::string UncertaintyGrid(const calib::IntrinsicsResult& r) {
  const calib::IntrinsicsOptions defaults;
  std::string cells[3][3];
  for (const calib::ProjectionUncertainty& u : r.projection_uncertainty) {
    const int col = std::clamp(static_cast<int>(3 * u.pixel.x() / r.camera.width), 0, 2);
    const int row = std::clamp(static_cast<int>(3 * u.pixel.y() / r.camera.height), 0, 2);
    const bool good = u.std_px <= defaults.max_good_projection_std_px;
    cells[row][col] = fmt::format("<td class=\"{}\" title=\"pixel ({:.0f}, {:.0f})\">{:.3f} px</td>",
                                  good ? "good" : "warn", u.pixel.x(), u.pixel.y(), u.std_px);
  }
  std::ostringstream s;
  s << "<table class=\"grid\">";
  for (auto& row : cells) {
    s << "<tr>";
    for (const std::string& cell : row) s << (cell.empty() ? "<td></td>" : cell);
    s << "</tr>";
  }
  s << "</table>";
  return s.str();
}

const calib::RigCameraStatistics* RigStats(const calib::RigCalibrationResult& rig, const std::string& name) {
  for (const calib::RigCameraStatistics& s : rig.cameras)
    if (s.name == name) return &s;
  return nullptr;
}

// The top view's drawing plane. Floor world: +X right, +Z down the page (the subject's front,
// towards the viewer at the bottom); a camera's world: its x right, its z up the page (it looks up),
// seen from above (its -y). The view spans the cameras (and the board) with a margin.
struct TopViewPlane {
  bool floor = false;
  Eigen::Vector2d lo, hi;
  double scale = 1;  // px per m
  double ray = 0;    // length of the field-of-view wedges, m
  double width = 0, height = 0;

  Eigen::Vector2d ToPlane(const Eigen::Vector3d& p) const { return {p.x(), floor ? p.z() : -p.z()}; }
  Eigen::Vector2d Px(const Eigen::Vector2d& p) const { return {(p.x() - lo.x()) * scale, (p.y() - lo.y()) * scale}; }
};

TopViewPlane PlaneFor(const pipeline::SessionCalibration& calibration) {
  TopViewPlane v;
  v.floor = calibration.world == "floor";
  const Eigen::Vector2d extent = calib::BoardExtent(calibration.board);
  std::vector<Eigen::Vector2d> points;
  if (v.floor)
    for (double sx : {-0.5, 0.5})
      for (double sz : {-0.5, 0.5}) points.emplace_back(sx * extent.x(), sz * extent.y());
  for (const calib::RigCamera& c : calibration.rig_calibration.rig.cameras)
    points.push_back(v.ToPlane(c.T_world_cam.translation()));
  v.lo = points[0], v.hi = points[0];
  for (const Eigen::Vector2d& p : points) v.lo = v.lo.cwiseMin(p), v.hi = v.hi.cwiseMax(p);
  const double span = std::max({(v.hi - v.lo).maxCoeff(), 0.5});
  v.ray = 0.3 * span;
  v.lo -= Eigen::Vector2d::Constant(0.35 * span);
  v.hi += Eigen::Vector2d::Constant(0.35 * span);
  const double size = 520;
  v.scale = size / (v.hi - v.lo).maxCoeff();
  // Room on the right for the names of the cameras there.
  v.width = (v.hi.x() - v.lo.x()) * v.scale + 150, v.height = (v.hi.y() - v.lo.y()) * v.scale;
  return v;
}

// Grid lines every nice step, labelled in metres.
void DrawTopViewGrid(const TopViewPlane& v, std::ostringstream& s) {
  const double step = NiceStep(v.hi.x() - v.lo.x(), 6);
  for (double x = std::ceil(v.lo.x() / step) * step; x <= v.hi.x(); x += step) {
    const double u = v.Px({x, 0}).x();
    s << fmt::format(R"(<line x1="{:.1f}" y1="0" x2="{:.1f}" y2="{:.1f}" stroke="#e4e4e4"/>)", u, u, v.height);
    s << fmt::format(R"(<text x="{:.1f}" y="{:.1f}" class="tick" text-anchor="middle">{} m</text>)", u, v.height - 4,
                     Number(x));
  }
  for (double z = std::ceil(v.lo.y() / step) * step; z <= v.hi.y(); z += step) {
    const double y = v.Px({0, z}).y();
    s << fmt::format(R"(<line x1="0" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}" stroke="#e4e4e4"/>)", y, v.width, y);
    s << fmt::format(R"(<text x="4" y="{:.1f}" class="tick">{} m</text>)", y - 3, Number(v.floor ? z : -z));
  }
}

// The board where it lay on the floor, its printed top edge, and the world's +X and +Z.
void DrawFloorBoard(const TopViewPlane& v, const calib::Board& board, std::ostringstream& s) {
  const Eigen::Vector2d extent = calib::BoardExtent(board);
  const Eigen::Vector2d a = v.Px({-extent.x() / 2, -extent.y() / 2}), b = v.Px({extent.x() / 2, extent.y() / 2});
  s << fmt::format(R"(<rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}" fill="#bbb" stroke="#555">)"
                   R"(<title>the board on the floor (world origin at its centre)</title></rect>)",
                   a.x(), a.y(), b.x() - a.x(), b.y() - a.y());
  // The board's printed top edge (board +y = world -Z) is the edge at the smaller Z.
  s << fmt::format(R"(<line x1="{:.1f}" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}" stroke="#000" stroke-width="3"/>)", a.x(),
                   a.y(), b.x(), a.y());
  s << fmt::format(R"(<text x="{:.1f}" y="{:.1f}" class="tick" text-anchor="middle">board top edge</text>)",
                   (a.x() + b.x()) / 2, a.y() - 4);
  const Eigen::Vector2d o = v.Px({0, 0});
  s << fmt::format(R"(<line x1="{0:.1f}" y1="{1:.1f}" x2="{2:.1f}" y2="{1:.1f}" stroke="{3}" stroke-width="2"/>)"
                   R"(<text x="{2:.1f}" y="{4:.1f}" class="axis" fill="{3}">+X</text>)",
                   o.x(), o.y(), o.x() + 40, kBad, o.y() - 3);
  s << fmt::format(R"(<line x1="{0:.1f}" y1="{1:.1f}" x2="{0:.1f}" y2="{2:.1f}" stroke="#2a6fdb" stroke-width="2"/>)"
                   R"(<text x="{3:.1f}" y="{2:.1f}" class="axis" fill="#2a6fdb">+Z</text>)",
                   o.x(), o.y(), o.y() + 40, o.x() + 3);
}

// One camera: where it stands, where it looks (its optical axis and horizontal field of view).
void DrawTopViewCamera(const TopViewPlane& v, const calib::RigCamera& c, std::ostringstream& s) {
  const Eigen::Matrix3d R = c.T_world_cam.linear();
  const Eigen::Vector2d centre = v.ToPlane(c.T_world_cam.translation());
  const double half = c.camera.width / 2.0 / c.camera.fx();  // tan of half the horizontal field of view
  std::vector<Eigen::Vector2d> ends;
  for (double side : {-half, half}) {
    Eigen::Vector2d d = v.ToPlane(R * Eigen::Vector3d(side, 0, 1));
    if (d.norm() < 1e-9)
      d = Eigen::Vector2d(0, 0);  // looking straight down: no wedge
    else
      d.normalize();
    ends.push_back(v.Px(centre + v.ray * d));
  }
  const Eigen::Vector2d p = v.Px(centre);
  Eigen::Vector2d axis = v.ToPlane(R.col(2));
  if (axis.norm() > 1e-9) {
    axis = v.Px(centre + v.ray * axis.normalized());
    s << fmt::format(
        R"(<line x1="{:.1f}" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}" stroke="#2a6fdb" stroke-dasharray="4,3"/>)", p.x(),
        p.y(), axis.x(), axis.y());
  }
  s << fmt::format(R"(<polygon points="{:.1f},{:.1f} {:.1f},{:.1f} {:.1f},{:.1f}" fill="#2a6fdb" )"
                   R"(fill-opacity="0.08" stroke="#2a6fdb" stroke-opacity="0.5"/>)",
                   p.x(), p.y(), ends[0].x(), ends[0].y(), ends[1].x(), ends[1].y());
  const Eigen::Vector3d t = c.T_world_cam.translation();
  s << fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="5" fill="#2a6fdb">)"
                   R"(<title>{} at ({:.3f}, {:.3f}, {:.3f}) m</title></circle>)",
                   p.x(), p.y(), util::EscapeXml(c.camera.name), t.x(), t.y(), t.z());
  s << fmt::format(R"(<text x="{:.1f}" y="{:.1f}" class="label">{}{}</text>)", p.x() + 8, p.y() - 6,
                   util::EscapeXml(c.camera.name), v.floor ? fmt::format(" (height {:.2f} m)", t.y()) : "");
}

// The cameras seen from above (TopViewPlane) and, in the floor's world, the board where it lay.
std::string TopView(const pipeline::SessionCalibration& calibration) {
  const TopViewPlane v = PlaneFor(calibration);
  std::ostringstream s;
  s << fmt::format(R"(<svg class="topview" viewBox="0 0 {:.0f} {:.0f}" width="{:.0f}" height="{:.0f}">)", v.width,
                   v.height, v.width, v.height);
  DrawTopViewGrid(v, s);
  if (v.floor) DrawFloorBoard(v, calibration.board, s);
  for (const calib::RigCamera& c : calibration.rig_calibration.rig.cameras) DrawTopViewCamera(v, c, s);
  s << "</svg>";
  return s.str();
}

std::string Section(const pipeline::SessionCalibration& calibration, size_t c, const std::string& coverage_png) {
  const calib::IntrinsicsResult& r = *calibration.intrinsics[c];
  const std::string& name = calibration.camera_names[c];
  const calib::IntrinsicsOptions defaults;
  const bool in_rig = RigStats(calibration.rig_calibration, name) != nullptr;
  std::ostringstream s;
  s << fmt::format("<section id=\"{0}\"><h2>Camera {0}</h2>", util::EscapeXml(name));
  s << fmt::format(
      "<p class=\"figures\">{}x{} px, {}. <b>RMS {:.3f} px</b> over {} corners of {} views (of {} frames that show "
      "the board); {} corners rejected as outliers. Projection uncertainty at {:g} m: up to <b>{:.3f} px</b>.</p>",
      r.camera.width, r.camera.height, calib::CameraModelName(r.camera.model), r.rms_px, r.num_corners,
      r.used_views.size(), calibration.detection.views_per_camera[c], r.num_outliers, defaults.uncertainty_distance_m,
      r.max_projection_std_px);
  if (!in_rig) s << "<p class=\"badbox\">This camera is not in the rig (see the warnings at the top).</p>";
  if (r.advice.empty()) {
    s << "<p class=\"goodbox\">No advice: the views cover the image, the errors are small and the parameters are well "
         "determined.</p>";
  } else {
    s << "<div class=\"warnbox\"><b>Advice</b><ul>";
    for (const std::string& a : r.advice) s << "<li>" << util::EscapeXml(a) << "</li>";
    s << "</ul></div>";
  }
  s << "<div class=\"row\"><figure><img src=\"" << util::EscapeXml(coverage_png) << "\" alt=\"coverage map of "
    << util::EscapeXml(name)
    << "\"><figcaption>Coverage: every corner used (dot) and its error, magnified (line; green &lt; 2&times; RMS, "
       "orange &lt; "
       "4&times;, red beyond; red crosses: outliers). Shaded cells: no corner seen there &mdash; move the board into "
       "them.</figcaption></figure>";
  s << "<div><h3>Intrinsics</h3>" << IntrinsicsTable(r)
    << "<h3>Projection uncertainty</h3><p class=\"note\">How far (1&sigma;) a point 2 m away may land from where this "
       "calibration projects it, at the image's corners, edges and centre. Good: below "
    << Number(defaults.max_good_projection_std_px) << " px.</p>" << UncertaintyGrid(r) << "</div></div>";
  s << "<div class=\"row\"><figure>" << ResidualHistogram(r)
    << "<figcaption>Errors of the corners. Most should be below 2&times; the RMS; a long tail means bad "
       "corners.</figcaption></figure>";
  s << "<figure>" << ViewRmsChart(r)
    << "<figcaption>RMS of each view used, in the order recorded (hover for the frame). A view far above the dashed "
       "line "
       "had motion blur or a bent board.</figcaption></figure></div>";
  s << "</section>";
  return s.str();
}

// The intrinsics the rig file holds, as the bundle adjustment refined them; empty when it did not.
std::string RefinedIntrinsicsTable(const pipeline::SessionCalibration& calibration) {
  if (!calibration.intrinsics_refined) return "";
  std::ostringstream s;
  s << "<h3>Intrinsics as written (refined in the bundle adjustment)</h3><table><tr><th>camera</th><th>fx "
       "(px)</th><th>fy "
       "(px)</th><th>cx (px)</th><th>cy (px)</th></tr>";
  for (const calib::RigCamera& rc : calibration.rig_calibration.rig.cameras) {
    s << "<tr><td>" << util::EscapeXml(rc.camera.name) << "</td>";
    for (int k = 0; k < 4; ++k) {
      const double std = rc.intrinsics_std ? (*rc.intrinsics_std)[k] : std::numeric_limits<double>::quiet_NaN();
      s << fmt::format("<td>{:.3f}{}</td>", rc.camera.intrinsics[k],
                       std::isnan(std) ? "" : " &plusmn; " + StdCell(std, 3));
    }
    s << "</tr>";
  }
  s << "</table>";
  return s.str();
}

std::string RigSection(const pipeline::SessionCalibration& calibration) {
  const calib::RigCalibrationResult& rig = calibration.rig_calibration;
  std::ostringstream s;
  s << "<section id=\"rig\"><h2>Rig</h2>";
  const bool floor = calibration.world == "floor";
  s << fmt::format(
      "<p class=\"figures\">World: {}. {} instants with the board seen by several cameras{}, {} views, RMS "
      "<b>{:.3f} px</b>; the bundle adjustment {} after {} iterations.</p>",
      floor ? "the board on the floor (origin at its centre, +Y up, +X = the board's printed right, +Z "
              "towards its printed bottom edge)"
            : "camera " + util::EscapeXml(calibration.world) + "'s frame",
      rig.num_instants, floor ? fmt::format(" or on the floor ({} on the floor)", rig.num_floor_instants) : "",
      rig.num_views, rig.rms_px, rig.converged ? "converged" : "<b class=\"bad\">did not converge</b>", rig.iterations);
  s << "<div class=\"row\"><figure>" << TopView(calibration)
    << "<figcaption>Seen from above: each camera's position, its horizontal field of view and (dashed) where it looks. "
    << (floor ? "+X right, +Z down the page." : "The world camera's x right, its z (where it looks) up the page.")
    << "</figcaption></figure><div>";
  s << "<table><tr><th>camera</th><th>views</th><th>RMS (px)</th><th>position std x / y / z (mm)</th><th>rotation std "
       "x / y / "
       "z (deg)</th></tr>";
  for (const calib::RigCameraStatistics& c : rig.cameras) {
    std::string pos = "&ndash;", rot = "&ndash;";
    if (c.position_std_m)
      pos = fmt::format("{:.2f} / {:.2f} / {:.2f}", 1e3 * c.position_std_m->x(), 1e3 * c.position_std_m->y(),
                        1e3 * c.position_std_m->z());
    if (c.rotation_std_rad)
      rot = fmt::format("{:.3f} / {:.3f} / {:.3f}", kRadToDeg * c.rotation_std_rad->x(),
                        kRadToDeg * c.rotation_std_rad->y(), kRadToDeg * c.rotation_std_rad->z());
    s << fmt::format("<tr><td>{}</td><td>{}</td><td>{:.3f}</td><td>{}</td><td>{}</td></tr>", util::EscapeXml(c.name),
                     c.num_views, c.rms_px, pos, rot);
  }
  for (size_t i = 0; i < rig.excluded_cameras.size(); ++i)
    s << fmt::format("<tr class=\"badrow\"><td>{}</td><td colspan=\"4\">not in the rig: {}</td></tr>",
                     util::EscapeXml(rig.excluded_cameras[i]), util::EscapeXml(rig.excluded_reasons[i]));
  s << "</table><p class=\"note\">Standard deviations from the bundle adjustment's covariance (variance factor "
    << fmt::format("{:.2f}", rig.variance_factor)
    << ": about 1 when the detector's corner covariances are right). The world camera's are 0 by definition. "
    << (calibration.intrinsics_refined
            ? "The intrinsics were refined with the poses, from every camera's views at once."
            : "They hold the intrinsics as calibrated above (--no-refine-intrinsics), whose own "
              "uncertainty adds to them.")
    << "</p>" << RefinedIntrinsicsTable(calibration) << "</div></div></section>";
  return s.str();
}

}  // namespace

void WriteCalibrationReport(const pipeline::SessionCalibration& calibration, const std::string& rig_file,
                            const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the report folder " + dir + ": " + ec.message());
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>hanimcap calibration: "
       << util::EscapeXml(calibration.session) << "</title><style>" << svg::kReportStyle << "</style></head><body>\n";
  html << "<h1>Calibration of " << util::EscapeXml(calibration.session) << "</h1>";
  const calib::Board& b = calibration.board;
  html << fmt::format("<p>Board {}: {} x {} tags ({}), {:g} mm black squares. Rig written to <code>{}</code>.</p>",
                      util::EscapeXml(calibration.board_file), b.cols, b.rows, util::EscapeXml(b.family),
                      1e3 * b.tag_size, util::EscapeXml(rig_file));
  if (!calibration.warnings.empty()) {
    html << "<div class=\"badbox\"><b>WARNING</b><ul>";
    for (const std::string& w : calibration.warnings) html << "<li>" << util::EscapeXml(w) << "</li>";
    html << "</ul></div>";
  }
  html << "<table><tr><th>camera</th><th>RMS (px)</th><th>views used</th><th>projection std (px)</th><th>in the "
          "rig</th><th>advice</th></tr>";
  for (size_t c = 0; c < calibration.camera_names.size(); ++c) {
    const std::string& name = calibration.camera_names[c];
    const bool in_rig = RigStats(calibration.rig_calibration, name) != nullptr;
    if (!calibration.intrinsics[c]) {
      html << fmt::format("<tr class=\"badrow\"><td>{}</td><td colspan=\"5\">not calibrated</td></tr>",
                          util::EscapeXml(name));
      continue;
    }
    const calib::IntrinsicsResult& r = *calibration.intrinsics[c];
    html << fmt::format(
        "<tr><td><a href=\"#{0}\">{0}</a></td><td>{1:.3f}</td><td>{2}</td><td>{3:.3f}</td><td "
        "class=\"{4}\">{5}</td><td "
        "class=\"{6}\">{7}</td></tr>",
        util::EscapeXml(name), r.rms_px, r.used_views.size(), r.max_projection_std_px, in_rig ? "good" : "warn",
        in_rig ? "yes" : "NO", r.advice.empty() ? "good" : "warn",
        r.advice.empty() ? "none" : fmt::format("{} item{}", r.advice.size(), r.advice.size() == 1 ? "" : "s"));
  }
  html << "</table>\n";
  for (size_t c = 0; c < calibration.camera_names.size(); ++c) {
    if (!calibration.intrinsics[c]) continue;
    const std::string png = calibration.camera_names[c] + "_coverage.png";
    const calib::IntrinsicsResult& r = *calibration.intrinsics[c];
    calib::WriteCoverageMap(r, r.camera.width, r.camera.height, (std::filesystem::path(dir) / png).string());
    html << Section(calibration, c, png) << "\n";
  }
  html << RigSection(calibration) << "\n</body></html>\n";
  util::WriteTextFileAtomically((std::filesystem::path(dir) / "index.html").string(), html.str());
}

}  // namespace hanimcap::report
