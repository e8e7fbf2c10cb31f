#include "calib/camera_lens.h"

namespace hanimcap::calib {

capture::LensUndistortion LensOf(const Camera& camera) {
  capture::LensUndistortion lens;
  lens.undistort = [camera](const Eigen::Vector2d& pixel, Eigen::Vector2d* undistorted) {
    Eigen::Vector2d xy;
    if (!PixelToNormalized(camera, pixel, &xy)) return false;
    *undistorted = {camera.fx() * xy.x() + camera.cx(), camera.fy() * xy.y() + camera.cy()};
    return true;
  };
  lens.distort = [camera](const Eigen::Vector2d& undistorted, Eigen::Vector2d* pixel) {
    const Eigen::Vector3d ray((undistorted.x() - camera.cx()) / camera.fx(),
                              (undistorted.y() - camera.cy()) / camera.fy(), 1);
    return ProjectPoint(camera, ray, pixel);
  };
  return lens;
}

}  // namespace hanimcap::calib
