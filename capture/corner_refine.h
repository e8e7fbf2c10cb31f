// Sub-pixel tag corners from the image itself: each side of the black square is fitted as a line
// through the edge's crossings of the pixel columns (or rows) across it, and the corners are the
// intersections of neighbouring lines. A crossing is the centroid of the pixel differences, which
// needs no model of the edge's profile and is unbiased for any symmetric blur (lens, compression).
// apriltag 3.3's own corners are half a pixel off OpenCV's convention and its edge refinement is
// biased (docs/BENCHMARKS.md measures both); this replaces them.
#pragma once

#include <array>
#include <functional>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "capture/tag_observation.h"

namespace hanimcap::capture {

// A lens, for the refinement only: the map from image pixels to the pixels of an ideal pinhole
// camera (same focal length and principal point, no distortion), where the tag's straight edges
// are straight again, and back. A lens bends them in the image; a straight line fitted to a bent
// edge and intersected with its neighbour puts the corner outside the tag (most on fisheyes, far
// off the axis; docs/BENCHMARKS.md). capture does not know calib's camera models, so the caller
// wraps its own (e.g. calib::PixelToNormalized and calib::ProjectPoint).
// Each returns false where it has no answer (outside the model's valid field).
struct LensUndistortion {
  std::function<bool(const Eigen::Vector2d& pixel, Eigen::Vector2d* undistorted)> undistort;
  std::function<bool(const Eigen::Vector2d& undistorted, Eigen::Vector2d* pixel)> distort;

  explicit operator bool() const { return undistort && distort; }
};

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
  // Cells across the black square (apriltag's width_at_border: tag36h11 8, tagStandard41h12 5).
  // The window searched across each edge stays within one cell of it, clear of the data cells.
  int cells_across = 8;
  // Edges with less contrast than this (white minus black, DN) are refused: too dark, too blurred,
  // or not an edge at all.
  double min_contrast = 20;
  // A side whose contrast is below this fraction of the strongest side's is refused: the printed
  // margin or ring beside it is hidden, and the edge found there is an occluder's or another
  // card's. On renders fully visible tags measure 0.90-1.00 and a tag whose margin an arm hides in
  // part 0.75; real light falls off across a tag, so real tags reach 0.5 (docs/BENCHMARKS.md) and
  // are kept by the detector with apriltag's corners.
  double min_contrast_ratio = 0.8;
  // Edges whose crossings scatter about their line by more than this (RMS, px) are refused:
  // something (an arm, a specular spot) crosses the edge, so the line is not the tag's.
  double max_edge_rms_px = 0.2;
  // Empty: edges are straight lines in the image. Set: the crossings are still found in the image,
  // then the lines are fitted and intersected in the lens's undistorted pixels, and the corners
  // mapped back (their covariance through the map's Jacobian, by central differences). Every
  // threshold above stays in image pixels.
  LensUndistortion lens;

  // Check(): throws std::invalid_argument naming the field for cells_across below 1, a search_px
  // that is negative or not finite, or an end_margin outside [0, 0.5) (nothing of the side left).
  void Check() const;
};

struct CornerRefinement {
  bool ok = false;
  RefineFailure failure = RefineFailure::kNone;  // why not ok
  std::array<Eigen::Vector2d, 4> corners;        // same order as the input
  std::array<Eigen::Matrix2d, 4> corner_cov;     // px^2, from the line fits' residuals
  double contrast = 0;                           // mean white minus black level across the edges, DN
  double edge_rms = 0;                           // RMS distance of the edge crossings from their fitted lines, px
};

// Refines the corners of one tag's black square in `gray` (CV_8UC1). `corners` are in OpenCV's
// pixel convention and in apriltag's order (any consistent winding works; the border may be dark
// inside, as in tag36h11, or light inside, as in tagStandard41h12's reversed border; set
// cells_across for the family). Returns ok=false when an edge cannot be fitted: too little
// contrast, a side leaving the image, a side much weaker than the others, crossings that do not lie
// on a line, a corner that moved too far. Throws std::invalid_argument for options that fail Check().
CornerRefinement RefineTagCorners(const cv::Mat& gray, const std::array<Eigen::Vector2d, 4>& corners,
                                  const CornerRefineOptions& options = {});

}  // namespace hanimcap::capture
