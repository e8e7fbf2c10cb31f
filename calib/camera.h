// One camera: its lens model, intrinsics and distortion, and the projection between its frame and
// its pixels. Camera frame = OpenCV (x right, y down, z forward); pixels = OpenCV's convention (the
// centre of the top-left pixel is (0, 0), so the image spans [-0.5, width - 0.5] x [-0.5, height - 0.5]).
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include <Eigen/Core>

namespace hanimcap::calib {

enum class CameraModel {
  kPinholeRadtan,       // pinhole + OpenCV radial-tangential: k1 k2 p1 p2 k3 (cv::projectPoints, Kalibr radtan)
  kFisheyeEquidistant,  // equidistant fisheye: k1 k2 k3 k4 (cv::fisheye, Kalibr pinhole-equi)
};

const char* CameraModelName(CameraModel model);  // "pinhole-radtan" | "fisheye-equidistant"
bool ParseCameraModel(std::string_view name, CameraModel* model);
int NumDistortionParams(CameraModel model);  // 5 | 4

// The parameters live in two plain arrays so that calibration can hand them to Ceres as parameter
// blocks as they are (intrinsics.data(), distortion.data()), and hold either block constant.
struct Camera {
  std::string name;
  CameraModel model = CameraModel::kPinholeRadtan;
  int width = 0;                       // pixels
  int height = 0;                      // pixels
  std::array<double, 4> intrinsics{};  // fx, fy, cx, cy in pixels
  // kPinholeRadtan: k1 k2 p1 p2 k3 (OpenCV's order); kFisheyeEquidistant: k1 k2 k3 k4, and [4] = 0.
  std::array<double, 5> distortion{};

  double fx() const { return intrinsics[0]; }
  double fy() const { return intrinsics[1]; }
  double cx() const { return intrinsics[2]; }
  double cy() const { return intrinsics[3]; }
  int num_distortion() const { return NumDistortionParams(model); }

  bool operator==(const Camera&) const = default;
};

// Normalised image point (x/z, y/z) -> distorted normalised point, before the focal lengths and
// the principal point apply. Templated so that Ceres can differentiate it (ceres::Jet).
template <typename T>
void DistortNormalized(CameraModel model, const T* distortion, const T xy[2], T xy_distorted[2]) {
  using std::atan;
  using std::sqrt;
  const T& x = xy[0];
  const T& y = xy[1];
  const T r2 = x * x + y * y;
  if (model == CameraModel::kPinholeRadtan) {
    const T& k1 = distortion[0];
    const T& k2 = distortion[1];
    const T& p1 = distortion[2];
    const T& p2 = distortion[3];
    const T& k3 = distortion[4];
    const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
    xy_distorted[0] = x * radial + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x);
    xy_distorted[1] = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * x * y;
    return;
  }
  // Equidistant: the image radius is theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8), with theta
  // the angle off the optical axis, so the point is scaled by theta_d / r with r = tan(theta).
  // atan(r) / r is written as a function of r^2 near the axis: sqrt has no derivative at 0, and
  // the series 1 - r^2/3 + r^4/5 is exact to double precision for r^2 < 1e-6 (next term r^6/7).
  T atan_r_over_r;
  if (r2 < T(1e-6)) {
    atan_r_over_r = T(1) - r2 / T(3) + r2 * r2 / T(5);
  } else {
    const T r = sqrt(r2);
    atan_r_over_r = atan(r) / r;
  }
  const T theta2 = r2 * atan_r_over_r * atan_r_over_r;
  const T& k1 = distortion[0];
  const T& k2 = distortion[1];
  const T& k3 = distortion[2];
  const T& k4 = distortion[3];
  const T scale = atan_r_over_r * (T(1) + theta2 * (k1 + theta2 * (k2 + theta2 * (k3 + theta2 * k4))));
  xy_distorted[0] = x * scale;
  xy_distorted[1] = y * scale;
}

// Camera-frame point -> pixel. Returns false (and leaves uv alone) for a point on or behind the
// camera's z = 0 plane. `intrinsics` = fx fy cx cy; `distortion` as in Camera::distortion.
template <typename T>
bool ProjectPoint(CameraModel model, const T* intrinsics, const T* distortion, const T p_cam[3], T uv[2]) {
  if (!(p_cam[2] > T(0))) return false;
  const T xy[2] = {p_cam[0] / p_cam[2], p_cam[1] / p_cam[2]};
  T xy_distorted[2];
  DistortNormalized(model, distortion, xy, xy_distorted);
  uv[0] = intrinsics[0] * xy_distorted[0] + intrinsics[2];
  uv[1] = intrinsics[1] * xy_distorted[1] + intrinsics[3];
  return true;
}

bool ProjectPoint(const Camera& camera, const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv);

// Inside the image area (pixel centres from (0, 0) to (width - 1, height - 1), plus half a pixel).
bool IsInImage(const Camera& camera, const Eigen::Vector2d& uv);

// Pixel -> normalised undistorted point (x/z, y/z) of the ray that projects there. The distortion is
// inverted by Newton's method to a residual of at most 1e-12 in normalised coordinates. Returns
// false instead of a wrong answer when there is no such ray in front of the camera, or when the
// lens model folds over between the principal point and the solution (distortion polynomials are
// only meaningful where they are monotonic; beyond that one pixel has several preimages).
bool PixelToNormalized(const Camera& camera, const Eigen::Vector2d& uv, Eigen::Vector2d* xy);

// Pixel -> unit ray in the camera frame (z > 0), under the same conditions as PixelToNormalized.
// For the fisheye model this stays accurate up to 90 degrees off the axis, where x/z, y/z do not.
bool UnprojectPixel(const Camera& camera, const Eigen::Vector2d& uv, Eigen::Vector3d* ray);

}  // namespace hanimcap::calib
