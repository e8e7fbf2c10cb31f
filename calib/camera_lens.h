// A calibrated camera's lens as the corner refinement takes it (capture::LensUndistortion), so
// that tags are detected with their edges straightened (capture/corner_refine.h says why).
#pragma once

#include "calib/camera.h"
#include "capture/corner_refine.h"

namespace hanimcap::calib {

// Pixels <-> the pixels of the same camera without distortion (fx x + cx, fy y + cy for the
// normalised ray (x, y)). Undistorting fails where PixelToNormalized does; the maps hold a copy of
// the camera, so the result outlives it and may be copied across threads.
capture::LensUndistortion LensOf(const Camera& camera);

}  // namespace hanimcap::calib
