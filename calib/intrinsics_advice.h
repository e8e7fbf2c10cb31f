// Advice for the person calibrating a camera: what to change in the recording (more views, the
// board in uncovered parts of the image, more tilt, sharper frames) when an intrinsic calibration's
// figures show it is not as good as it could be. CalibrateIntrinsics fills IntrinsicsResult::advice
// with it.
#pragma once

#include <string>
#include <vector>

#include "calib/intrinsics.h"

namespace hanimcap::calib {

// Plain-language lines, empty when nothing is wrong, judged against the options' advice thresholds
// (recommended_views, min_largest_tilt_deg, max_good_rms_px, max_good_projection_std_px,
// max_good_outlier_fraction). Reads every field of `result` but its advice.
std::vector<std::string> IntrinsicsAdvice(const IntrinsicsResult& result, const IntrinsicsOptions& options);

}  // namespace hanimcap::calib
