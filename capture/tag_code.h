// Reading a tag's code at a known quad, without searching for it: what the tracker uses to confirm
// that a predicted and refined quad still shows the tag it followed (cheaper than a detection).
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace hanimcap::capture {

// The projective map of the unit square of a tag's black square onto its quad (Heckbert's closed
// form): (0,0) -> q0, (1,0) -> q1, (1,1) -> q2, (0,1) -> q3, so (0, 0) is the printed tag's
// bottom-left corner and +y runs up the tag, in apriltag's corner order.
struct SquareToQuad {
  double a, b, c, d, e, f, g, h;

  explicit SquareToQuad(const std::array<Eigen::Vector2d, 4>& q);
  Eigen::Vector2d operator()(const Eigen::Vector2d& uv) const {
    const double w = 1 / (g * uv.x() + h * uv.y() + 1);
    return Eigen::Vector2d((a * uv.x() + b * uv.y() + c) * w, (d * uv.x() + e * uv.y() + f) * w);
  }
};

struct CodeCheck {
  int hamming = 99;   // bits that differ from the expected code (99: could not be read)
  double margin = 0;  // mean |sample - threshold| over the data bits, DN (like decision_margin)
};

// Samples the data bits of the tag with corners `corners` (OpenCV convention, apriltag order) in
// `gray` and compares them with the code of `id` in `family`, in the orientation that order
// implies.
CodeCheck CheckTagCode(const cv::Mat& gray, const std::array<Eigen::Vector2d, 4>& corners, const std::string& family,
                       int id);

}  // namespace hanimcap::capture
