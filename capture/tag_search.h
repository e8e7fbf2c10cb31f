// Looking for one known tag where a model predicts it, inside a window around the prediction: what
// reaches tags too small or too blurred for apriltag to decode. The tag's pattern (its family's
// cells, blurred as the camera blurs them) is aligned to the pixels by Gauss-Newton on the four
// corners, started from one of apriltag's undecoded quads in the window when one matches the
// prediction, else from the prediction itself. Identity is the caller's (the body model says which
// tag should be there); this file only accepts the pixels as that tag when they agree: the fit's
// residual at the image's noise level, the corners within the prediction's uncertainty, and the
// tag's own code explaining the pixels better than every other code the caller names, than its own
// code turned, and than a blank square.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "capture/tag_detector.h"
#include "capture/tag_observation.h"

namespace hanimcap::capture {

struct PredictedTag {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners;  // px, OpenCV's convention, apriltag's order
  double sigma_px = 1;                     // the prediction's uncertainty, per corner coordinate
};

struct TagSearchOptions {
  std::string family = "tag36h11";
  // The window: the predicted quad's box grown by window_sigmas * sigma_px, one cell of the tag and
  // the blur's reach on each side, the growth at most max_growth_px. Nothing outside it is read.
  double window_sigmas = 3;
  double max_growth_px = 40;
  // A quad of apriltag's is the fit's start when its corners lie within this many sigmas (RMS) of
  // the prediction's; the found corners must lie within max_corner_sigmas.
  double quad_match_sigmas = 3;
  double max_corner_sigmas = 3;
  // The camera's blur beyond a pixel's own area, px (Gaussian sigma): the lens and compression.
  double blur_sigma_px = 0.5;
  int max_iterations = 20;
  // What the pattern model leaves unexplained on a tag that is there, as a fraction of its contrast:
  // a blur that is not quite Gaussian, compression's ringing, the pixel grid. Added (in quadrature)
  // to the image's noise, it is the sigma the fit is judged by: JPEG flattens the noise of even
  // areas away, so the noise alone says too little.
  double model_error = 0.05;
  // Accepted only when the fit's RMS residual is at most this many times that sigma, its contrast
  // (white minus black) at least min_contrast DN, its shortest side at least min_side_px, and every
  // other code leaves at least min_code_gap more squared residual, in units of the sigma squared
  // (a log-likelihood ratio of 2 * min_code_gap).
  double max_residual_ratio = 2.0;
  double min_contrast = 20;
  double min_side_px = 4;
  double min_code_gap = 40;

  // Throws std::invalid_argument naming the field for a family hanimcap does not detect, or a
  // threshold that is not positive and finite (window_sigmas, max_growth_px and blur_sigma_px may
  // be 0).
  void Check() const;
};

// Why a search found nothing (kNone: found).
enum class SearchFailure {
  kNone,
  kOutsideImage,  // the window, or the fitted tag, leaves the image or the window
  kNoFit,         // the alignment did not converge or the quad it gives is not a tag's shape
  kLowContrast,
  kMovedTooFar,  // the fitted corners lie outside the prediction's uncertainty
  kResidual,     // the pixels do not look like the tag's pattern at the noise level
  kCode,         // another code, a turned one or a blank square explains them about as well
};
constexpr int kNumSearchFailures = 7;
const char* SearchFailureName(SearchFailure failure);  // "none", "outside", "no-fit", "low-contrast", ...

struct TagSearchResult {
  SearchFailure failure = SearchFailure::kNone;
  // When found: id, family, corners, their covariance (from the fit's Jacobian and residual),
  // margin = code_gap, predicted = kQuad or kAligned.
  TagObservation tag;
  double residual_rms = 0;  // DN
  double sigma = 0;         // DN, the noise and the model's error (TagSearchOptions::model_error)
  double contrast = 0;      // DN, white minus black
  double code_gap = 0;      // the nearest other code's extra squared residual / sigma^2
  int nearest_other = -1;   // the id of that code (-1: a blank square)
  int iterations = 0;

  bool found() const { return failure == SearchFailure::kNone; }
};

// The image's noise sigma, DN: the median absolute response of a Laplacian mask (Immerkaer's
// kernel) over every 4th row, scaled to a Gaussian's sigma; edges, being few, barely move the median.
double EstimateImageNoise(const cv::Mat& gray);

// One family's patterns and an apriltag quad search: not thread-safe, one per thread.
class TagSearch {
 public:
  // Throws std::invalid_argument for options that fail Check().
  explicit TagSearch(const TagSearchOptions& options = {});

  // Looks for tag predicted.id in `gray` (CV_8UC1) whose noise sigma is `noise_dn`. `others`: the
  // ids the pixels could show instead (the other tags of the subject); each must be a code of the
  // family (std::invalid_argument otherwise).
  TagSearchResult Find(const cv::Mat& gray, double noise_dn, const PredictedTag& predicted,
                       const std::vector<int>& others);

  // The pixels Find reads for `predicted` in an image of `image`'s size (clipped to it; empty for a
  // prediction that is not finite): the predicted quad's box grown as TagSearchOptions says.
  cv::Rect SearchWindow(cv::Size image, const PredictedTag& predicted) const;

  const TagSearchOptions& options() const { return options_; }

 private:
  TagSearchOptions options_;
  TagDetector quads_;
};

}  // namespace hanimcap::capture
