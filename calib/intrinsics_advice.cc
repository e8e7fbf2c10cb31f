#include "calib/intrinsics_advice.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

namespace hanimcap::calib {
namespace {

const char* QuarterName(int q) {
  static const char* names[] = {"top-left", "top-right", "bottom-left", "bottom-right"};
  return names[q];
}

}  // namespace

std::vector<std::string> IntrinsicsAdvice(const IntrinsicsResult& result, const IntrinsicsOptions& options) {
  const int width = result.camera.width;
  const int height = result.camera.height;
  std::vector<std::string> advice;
  const int num_used = static_cast<int>(result.used_views.size());
  if (num_used < options.recommended_views) {
    advice.push_back(fmt::format(
        "too few views: {} of at least {}; record more, with the board at different places, distances and tilts",
        num_used, options.recommended_views));
  }
  std::array<int, 4> quarter{};
  for (const IntrinsicsViewStats& v : result.views) {
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      if (v.outlier[k]) continue;
      quarter[(v.pixels[k].y() >= height / 2.0 ? 2 : 0) + (v.pixels[k].x() >= width / 2.0 ? 1 : 0)]++;
    }
  }
  bool quarter_missing = false;
  for (int q = 0; q < 4; ++q) {
    if (quarter[q] == 0) {
      quarter_missing = true;
      advice.push_back(fmt::format(
          "no corners seen in the {} quarter of the image: hold the board there too, close to the image corner",
          QuarterName(q)));
    }
  }
  const int empty = static_cast<int>(std::count(result.coverage.begin(), result.coverage.end(), 0));
  if (empty > 0 && !quarter_missing) {
    advice.push_back(
        fmt::format("{} of {} image cells have no corners (shaded in the coverage map): move the board into them; the "
                    "distortion is least known where no corner was seen",
                    empty, result.coverage.size()));
  }
  double largest_tilt = 0;
  for (const IntrinsicsViewStats& v : result.views) largest_tilt = std::max(largest_tilt, v.tilt_deg);
  if (largest_tilt < options.min_largest_tilt_deg) {
    advice.push_back(fmt::format(
        "tilt the board more: the largest tilt seen is {:.0f} degrees; hold it at 30-50 degrees to the camera, "
        "tilted left, right, up and down, so that the focal length is determined",
        largest_tilt));
  }
  if (result.rms_px > options.max_good_rms_px) {
    advice.push_back(fmt::format(
        "RMS {:.2f} px is high (good is 0.1-0.3 px): check focus and motion blur (shorter exposure), that the "
        "board is flat and that the board file matches the printout",
        result.rms_px));
  }
  const double outlier_fraction = result.num_corners ? double(result.num_outliers) / result.num_corners : 0;
  if (outlier_fraction > options.max_good_outlier_fraction) {
    advice.push_back(fmt::format(
        "{:.1f} % of the corners were rejected as outliers: check for a bent board, motion blur or reflections",
        100 * outlier_fraction));
  }
  if (!std::isfinite(result.intrinsics_std[0])) {
    advice.push_back(
        "the calibration is degenerate (its parameters are not all determined): add views with the board tilted "
        "and at different distances");
  } else if (result.max_projection_std_px > options.max_good_projection_std_px) {
    advice.push_back(fmt::format(
        "the projection is uncertain by up to {:.2f} px (at {:.1f} m): add views with the board near the image "
        "corners and edges",
        result.max_projection_std_px, options.uncertainty_distance_m));
  }
  return advice;
}

}  // namespace hanimcap::calib
