// The coverage map: a picture of one camera's intrinsic calibration for the person who recorded
// it, showing where in the image the board's corners were seen, how large their residuals are, and
// which cells no corner fell into, so that they know where to hold the board next time.
#pragma once

#include <string>

namespace hanimcap::calib {

struct IntrinsicsResult;  // calib/intrinsics.h

// The image area with every used corner (a dot), its residual magnified (a line, green below 2 x
// the RMS, orange below 4 x, red beyond; outliers as red crosses), the cells no corner fell into
// shaded, and a caption with the figures. Throws std::runtime_error when the PNG cannot be written.
void WriteCoverageMap(const IntrinsicsResult& result, int width, int height, const std::string& png_path);

}  // namespace hanimcap::calib
