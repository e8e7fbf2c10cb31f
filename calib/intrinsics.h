// Intrinsic calibration of one camera from its views of an AprilGrid board: an OpenCV initial
// estimate, then a Ceres refinement of the intrinsics, the distortion and every used view's board
// pose, weighted by the detector's corner covariances, with a robust loss and outlier rejection;
// and what a person needs to judge it (standard deviations, per-view errors, image coverage,
// projection uncertainty, advice from calib/intrinsics_advice.h; calib/coverage_map.h draws it).
// Rig calibration calls it for each camera's initial intrinsics.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/board.h"
#include "calib/board_view.h"
#include "calib/camera.h"
#include "calib/coverage_map.h"  // WriteCoverageMap, which callers of CalibrateIntrinsics draw

namespace hanimcap::calib {

struct IntrinsicsOptions {
  CameraModel model = CameraModel::kPinholeRadtan;
  // Pinhole only: estimate k3 too. Off by default: for ordinary webcam lenses k3 is poorly
  // determined, trades off against k1 and k2 and extrapolates badly beyond the corners seen.
  bool fit_k3 = false;

  // View selection. Consecutive frames of a hand-held board are nearly the same view; up to
  // max_views are chosen greedily, each time the view that adds the most image cells not yet
  // covered and differs most in pose (orientation, distance, place in the image) from those chosen.
  // 0 = use every usable view.
  int max_views = 60;
  // Fewer usable views than this is an error (std::invalid_argument): the solution is not
  // determined reliably. Below recommended_views the result comes with advice.
  int min_views = 8;
  int recommended_views = 20;
  // A view needs this many corners (4 per tag) for its pose; views with fewer are not used.
  int min_corners_per_view = 16;

  // Residuals are whitened by each corner's covariance, so they are in units of the detector's
  // sigma. The Huber loss starts at loss_scale times the robust sigma of the current residuals
  // (the median residual norm / 1.1774, the Rayleigh median), which keeps it from downweighting
  // good corners when the detector's covariances are too small or too large.
  double loss_scale = 3.0;
  // Outlier rejection: after each robust fit, corners whose whitened residual norm exceeds
  // outlier_sigma robust sigmas are left out and the fit is repeated, until the set of outliers
  // stops changing or after max_outlier_passes. For Gaussian noise 5 sigma rejects 4e-6 of the
  // good corners (a 2-D residual norm exceeds k sigma with probability exp(-k^2 / 2)). The last
  // fit, whose covariance is reported, is plain least squares on the inliers.
  double outlier_sigma = 5.0;
  int max_outlier_passes = 5;
  int max_iterations = 100;  // Ceres iterations per fit

  // The coverage grid over the image (cells seen by the used views' corners).
  int coverage_cols = 8;
  int coverage_rows = 6;

  // Projection uncertainty is reported for points at this distance from the camera (metres), on
  // the rays through the image centre, the middle of each edge and each image corner.
  double uncertainty_distance_m = 2.0;

  // Advice thresholds.
  double min_largest_tilt_deg = 30;  // the most tilted used view should be tilted at least this
  double max_good_rms_px = 0.5;      // typical good RMS is 0.1-0.3 px
  double max_good_projection_std_px = 0.2;
  double max_good_outlier_fraction = 0.02;

  // Check(): throws std::invalid_argument naming the field for a negative max_views or
  // max_iterations, coverage_cols or coverage_rows below 1, or an outlier_sigma or
  // uncertainty_distance_m that is not positive. CalibrateIntrinsics calls it first.
  void Check() const;
};

struct IntrinsicsViewStats {
  int input_index = 0;  // index into CalibrateIntrinsics' `views`
  uint64_t seq = 0;
  Eigen::Isometry3d T_cam_board = Eigen::Isometry3d::Identity();  // p_cam = T_cam_board * p_board
  double tilt_deg = 0;  // angle between the board's normal and the optical axis
  double rms_px = 0;    // over this view's inlier corners
  int num_corners = 0;  // all corners of the view, inliers and outliers
  int num_outliers = 0;
  // Per corner, in the view's order: the observed pixel, projected minus observed (px), and
  // whether it was rejected. The coverage map draws them.
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector2d> residuals;
  std::vector<bool> outlier;
};

// The standard deviation of the projection of a point, propagated from the covariance of all the
// fitted parameters in the way of mrcal: the point, fixed at `distance_m` along the ray through
// `pixel`, is carried into every used view's board frame and back through the perturbed poses
// (averaged), then projected with the perturbed intrinsics. This counts what a user relies on:
// the camera frame itself is only known through the board poses.
struct ProjectionUncertainty {
  Eigen::Vector2d pixel;
  double std_px = 0;  // sqrt of the larger eigenvalue of the 2x2 projection covariance
};

struct IntrinsicsResult {
  Camera camera;
  // Standard deviations from Ceres' covariance of the final fit, scaled by the residual variance
  // (chi^2 / degrees of freedom), so they stay right when the detector's covariances are off by a
  // factor. Order of Camera::intrinsics and Camera::distortion; 0 for parameters held fixed (k3
  // unless fit_k3, the fisheye's fifth entry). Infinity when the problem is degenerate (see advice).
  std::array<double, 4> intrinsics_std{};
  std::array<double, 5> distortion_std{};
  double rms_px = 0;  // RMS reprojection error over the inlier corners, px (2-D, as OpenCV's)
  // The whitened residuals' sigma: about 1 when the detector's covariances are right.
  double residual_sigma = 0;
  int num_corners = 0;  // over the used views
  int num_outliers = 0;
  int num_usable_views = 0;                // input views with enough corners and a pose
  std::vector<int> used_views;             // indices into the input, in the order chosen
  std::vector<IntrinsicsViewStats> views;  // parallel to used_views
  // Inlier corners per cell, row-major, coverage_rows x coverage_cols.
  int coverage_cols = 0;
  int coverage_rows = 0;
  std::vector<int> coverage;
  std::vector<ProjectionUncertainty> projection_uncertainty;  // centre, edge middles, corners
  double max_projection_std_px = 0;
  std::vector<std::string> advice;  // plain-language, empty when nothing is wrong
};

// Calibrates one camera of `width` x `height` pixels from its board views (each view's `camera`
// field is not looked at). Throws std::invalid_argument, saying what to do, when the options fail
// Check(), the board is not decodable, the image size is not positive, or fewer than
// options.min_views views have options.min_corners_per_view corners and a pose; std::runtime_error
// when the fit fails.
IntrinsicsResult CalibrateIntrinsics(const Board& board, const std::vector<BoardView>& views, int width, int height,
                                     const IntrinsicsOptions& options = {});

}  // namespace hanimcap::calib
