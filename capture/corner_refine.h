// Sub-pixel tag corners from the image itself: each side of the black square is fitted as a line
// to the intensity profile across it, and the corners are the intersections of neighbouring lines.
// apriltag 3.3's own corners are half a pixel off OpenCV's convention and its edge refinement is
// biased (docs/BENCHMARKS.md measures both); this replaces them.
#pragma once

#include <array>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace capture {

struct CornerRefineOptions {
  // How far from the initial side the edge is searched, across it, in pixels. apriltag's corners
  // are within a pixel; a tracked tag's predicted corners may be several pixels off, so the tracker
  // asks for more.
  double search_px = 2.0;
  // Ends of each side left out of the fit, as a fraction of its length: near the corners the
  // neighbouring side and the white margin mix into the profile.
  double end_margin = 0.12;
  // Refined corners further than this from the initial ones are refused (the fit locked on to
  // something else): search_px plus this slack.
  double max_move_slack_px = 1.0;
  int iterations = 2;  // refits with the lines of the previous pass (sharper once close)
};

struct CornerRefinement {
  bool ok = false;
  std::array<Eigen::Vector2d, 4> corners;     // same order as the input
  std::array<Eigen::Matrix2d, 4> corner_cov;  // px^2, from the line fits' residuals
  double contrast = 0;  // mean white minus black level across the edges, DN
  double edge_rms = 0;  // RMS of the edge fits' residuals, DN
};

// Refines the corners of one tag's black square in `gray` (CV_8UC1). `corners` are in OpenCV's
// pixel convention and in apriltag's order (any consistent winding works). Returns ok=false when
// an edge cannot be fitted: too little contrast, a side leaving the image, a corner that moved too
// far.
CornerRefinement RefineTagCorners(const cv::Mat& gray, const std::array<Eigen::Vector2d, 4>& corners,
                                  const CornerRefineOptions& options = {});

}  // namespace capture
