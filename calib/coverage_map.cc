#include "calib/coverage_map.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/intrinsics.h"
#include "util/text_file.h"

namespace hanimcap::calib {

void WriteCoverageMap(const IntrinsicsResult& result, int width, int height, const std::string& png_path) {
  // Large sensors are drawn at most 1600 px wide, so the picture fits a screen.
  const double scale = std::min(1.0, 1600.0 / width);
  const int caption_height = 24 * (2 + static_cast<int>(result.advice.size()));
  const cv::Size area(static_cast<int>(std::lround(width * scale)), static_cast<int>(std::lround(height * scale)));
  cv::Mat image(area.height + caption_height, area.width, CV_8UC3, cv::Scalar(40, 40, 40));
  auto to_px = [&](const Eigen::Vector2d& uv) { return cv::Point2d((uv.x() + 0.5) * scale, (uv.y() + 0.5) * scale); };
  const int cols = std::max(result.coverage_cols, 1);
  const int rows = std::max(result.coverage_rows, 1);
  for (int r = 0; r < result.coverage_rows; ++r) {
    for (int c = 0; c < result.coverage_cols; ++c) {
      const cv::Point p0(c * area.width / cols, r * area.height / rows);
      const cv::Point p1((c + 1) * area.width / cols, (r + 1) * area.height / rows);
      if (result.coverage[r * cols + c] == 0) cv::rectangle(image, p0, p1, cv::Scalar(40, 40, 140), cv::FILLED);
      cv::rectangle(image, p0, p1, cv::Scalar(90, 90, 90), 1);
    }
  }
  // Residuals are magnified so that the RMS is drawn about 10 px long, by a round factor.
  double magnify = 1;
  if (result.rms_px > 0) {
    const double want = 10.0 / (result.rms_px * scale);
    const double decade = std::pow(10.0, std::floor(std::log10(want)));
    for (double m : {1.0, 2.0, 5.0, 10.0}) {
      if (m * decade <= want) magnify = m * decade;
    }
  }
  const cv::Scalar green(80, 200, 80), orange(0, 160, 255), red(60, 60, 255), white(230, 230, 230);
  for (const IntrinsicsViewStats& v : result.views) {
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      const cv::Point2d p = to_px(v.pixels[k]);
      if (v.outlier[k]) {
        cv::drawMarker(image, p, red, cv::MARKER_TILTED_CROSS, 9, 2, cv::LINE_AA);
        continue;
      }
      const double e = v.residuals[k].norm();
      const cv::Scalar colour = e < 2 * result.rms_px ? green : e < 4 * result.rms_px ? orange : red;
      cv::line(image, p, p + cv::Point2d(v.residuals[k].x(), v.residuals[k].y()) * magnify * scale, colour, 1,
               cv::LINE_AA);
      cv::circle(image, p, 1, white, cv::FILLED);
    }
  }
  const std::string caption =
      fmt::format("{} fx {:.2f}+-{:.2f} fy {:.2f}+-{:.2f} cx {:.2f}+-{:.2f} cy {:.2f}+-{:.2f}",
                  CameraModelName(result.camera.model), result.camera.fx(), result.intrinsics_std[0],
                  result.camera.fy(), result.intrinsics_std[1], result.camera.cx(), result.intrinsics_std[2],
                  result.camera.cy(), result.intrinsics_std[3]);
  const std::string figures = fmt::format(
      "RMS {:.3f} px, {} views, {} corners, {} outliers (x); residuals x{:g}; projection std <= {:.3f} px; "
      "shaded: no corners",
      result.rms_px, result.views.size(), result.num_corners, result.num_outliers, magnify,
      result.max_projection_std_px);
  int y = area.height + 17;
  for (const std::string& line : {caption, figures}) {
    cv::putText(image, line, cv::Point(6, y), cv::FONT_HERSHEY_SIMPLEX, 0.45, white, 1, cv::LINE_AA);
    y += 24;
  }
  for (const std::string& line : result.advice) {
    cv::putText(image, line, cv::Point(6, y), cv::FONT_HERSHEY_SIMPLEX, 0.45, orange, 1, cv::LINE_AA);
    y += 24;
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw std::runtime_error("WriteCoverageMap: cannot encode " + png_path);
  util::WriteFileAtomically(png_path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

}  // namespace hanimcap::calib
