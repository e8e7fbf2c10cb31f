// Reading a tag's code at a known quad, without searching for it: what the tracker uses to confirm
// that a predicted and refined quad still shows the tag it followed (cheaper than a detection).
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace hanimcap::capture {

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
