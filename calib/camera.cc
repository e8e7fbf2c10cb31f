#include "calib/camera.h"

#include <numbers>

#include <ceres/jet.h>

#include <Eigen/LU>

namespace hanimcap::calib {

const char* CameraModelName(CameraModel model) {
  switch (model) {
    case CameraModel::kPinholeRadtan:
      return "pinhole-radtan";
    case CameraModel::kFisheyeEquidistant:
      return "fisheye-equidistant";
  }
  return "?";
}

bool ParseCameraModel(std::string_view name, CameraModel* model) {
  for (CameraModel m : {CameraModel::kPinholeRadtan, CameraModel::kFisheyeEquidistant}) {
    if (name == CameraModelName(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

int NumDistortionParams(CameraModel model) { return model == CameraModel::kPinholeRadtan ? 5 : 4; }

bool ProjectPoint(const Camera& camera, const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv) {
  return ProjectPoint(camera.model, camera.intrinsics.data(), camera.distortion.data(), p_cam.data(), uv->data());
}

bool IsInImage(const Camera& camera, const Eigen::Vector2d& uv) {
  return uv.x() >= -0.5 && uv.x() <= camera.width - 0.5 && uv.y() >= -0.5 && uv.y() <= camera.height - 0.5;
}

namespace {

// The answer is accepted when the Newton step that would still follow is below this, in
// normalised coordinates (radians for the fisheye angle); doubles reach about 1e-16.
constexpr double kTolerance = 1e-12;
constexpr int kMaxIterations = 100;
constexpr int kMaxHalvings = 40;
// How finely the path from the principal point to the answer is checked for a fold of the model.
constexpr int kFoldSamples = 64;

// The distorted normalised point at xy and its 2x2 Jacobian, by the same template Ceres uses.
void DistortWithJacobian(const Camera& camera, const Eigen::Vector2d& xy, Eigen::Vector2d* distorted,
                         Eigen::Matrix2d* jacobian) {
  using Jet = ceres::Jet<double, 2>;
  std::array<Jet, 5> k;
  for (int i = 0; i < 5; ++i) k[i] = Jet(camera.distortion[i]);
  const Jet in[2] = {Jet(xy.x(), 0), Jet(xy.y(), 1)};
  Jet out[2];
  DistortNormalized(camera.model, k.data(), in, out);
  *distorted << out[0].a, out[1].a;
  jacobian->row(0) = out[0].v.transpose();
  jacobian->row(1) = out[1].v.transpose();
}

// Pinhole radtan: solve Distort(xy) = target by Newton's method from xy = target (the distortion is
// the identity plus small terms, so the distorted point is the natural start), halving steps that
// would increase the residual, which a full step can do where the polynomial bends strongly.
bool UndistortRadtan(const Camera& camera, const Eigen::Vector2d& target, Eigen::Vector2d* xy) {
  Eigen::Vector2d x = target;
  Eigen::Vector2d distorted;
  Eigen::Matrix2d jacobian;
  DistortWithJacobian(camera, x, &distorted, &jacobian);
  double residual = (distorted - target).norm();
  Eigen::Vector2d step = Eigen::Vector2d::Zero();
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    if (!(jacobian.determinant() > 0)) return false;  // on or past a fold: no unique answer
    step = jacobian.lu().solve(target - distorted);
    if (residual == 0 || step.norm() <= 1e-16 * (1 + x.norm())) break;  // at the rounding floor
    bool improved = false;
    double t = 1;
    for (int halving = 0; halving < kMaxHalvings && !improved; ++halving, t *= 0.5) {
      const Eigen::Vector2d x_new = x + t * step;
      Eigen::Vector2d distorted_new;
      Eigen::Matrix2d jacobian_new;
      DistortWithJacobian(camera, x_new, &distorted_new, &jacobian_new);
      const double residual_new = (distorted_new - target).norm();
      if (residual_new < residual) {
        x = x_new;
        distorted = distorted_new;
        jacobian = jacobian_new;
        residual = residual_new;
        improved = true;
      }
    }
    if (!improved) {  // no step reduces the residual any more: measure how far off we still are
      step = jacobian.lu().solve(target - distorted);
      break;
    }
  }
  if (!(step.norm() <= kTolerance) || !x.allFinite()) return false;
  // Newton can converge to a preimage beyond a fold of the polynomial (where far-off rays map
  // back into the image); only the branch connected to the principal point is the lens.
  for (int i = 1; i <= kFoldSamples; ++i) {
    Eigen::Vector2d d;
    Eigen::Matrix2d j;
    DistortWithJacobian(camera, x * (static_cast<double>(i) / kFoldSamples), &d, &j);
    if (!(j.determinant() > 0)) return false;
  }
  *xy = x;
  return true;
}

// Equidistant fisheye: the distortion is radial in the angle theta off the axis, so it inverts in
// one dimension: solve theta (1 + k1 theta^2 + ... + k4 theta^8) = theta_d, starting at theta_d.
bool UnprojectEquidistant(const Camera& camera, const Eigen::Vector2d& distorted, Eigen::Vector3d* ray) {
  const double theta_d = distorted.norm();
  if (theta_d == 0) {
    *ray = Eigen::Vector3d::UnitZ();
    return true;
  }
  const auto& k = camera.distortion;
  const auto radius = [&](double t) {
    const double t2 = t * t;
    return t * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
  };
  const auto slope = [&](double t) {
    const double t2 = t * t;
    return 1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])));
  };
  double theta = theta_d;
  double residual = std::abs(radius(theta) - theta_d);
  double step = 0;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    const double s = slope(theta);
    if (!(s > 0)) return false;
    step = (theta_d - radius(theta)) / s;
    if (residual == 0 || std::abs(step) <= 1e-16 * (1 + theta)) break;
    bool improved = false;
    double t = 1;
    for (int halving = 0; halving < kMaxHalvings && !improved; ++halving, t *= 0.5) {
      const double theta_new = theta + t * step;
      const double residual_new = std::abs(radius(theta_new) - theta_d);
      if (residual_new < residual) {
        theta = theta_new;
        residual = residual_new;
        improved = true;
      }
    }
    if (!improved) {
      step = (theta_d - radius(theta)) / slope(theta);
      break;
    }
  }
  if (!(std::abs(step) <= kTolerance) || !(theta >= 0 && theta < std::numbers::pi / 2)) return false;
  for (int i = 1; i <= kFoldSamples; ++i) {
    if (!(slope(theta * i / kFoldSamples) > 0)) return false;
  }
  const Eigen::Vector2d direction = distorted / theta_d;
  *ray << std::sin(theta) * direction, std::cos(theta);
  return true;
}

// Pixel -> distorted normalised point: undo the focal lengths and the principal point.
bool PixelToDistorted(const Camera& camera, const Eigen::Vector2d& uv, Eigen::Vector2d* distorted) {
  if (!(camera.fx() > 0 && camera.fy() > 0) || !uv.allFinite()) return false;
  *distorted << (uv.x() - camera.cx()) / camera.fx(), (uv.y() - camera.cy()) / camera.fy();
  return distorted->allFinite();
}

}  // namespace

bool PixelToNormalized(const Camera& camera, const Eigen::Vector2d& uv, Eigen::Vector2d* xy) {
  Eigen::Vector2d distorted;
  if (!PixelToDistorted(camera, uv, &distorted)) return false;
  if (camera.model == CameraModel::kPinholeRadtan) return UndistortRadtan(camera, distorted, xy);
  Eigen::Vector3d ray;
  if (!UnprojectEquidistant(camera, distorted, &ray)) return false;
  *xy = ray.head<2>() / ray.z();
  return true;
}

bool UnprojectPixel(const Camera& camera, const Eigen::Vector2d& uv, Eigen::Vector3d* ray) {
  Eigen::Vector2d distorted;
  if (!PixelToDistorted(camera, uv, &distorted)) return false;
  if (camera.model == CameraModel::kFisheyeEquidistant) return UnprojectEquidistant(camera, distorted, ray);
  Eigen::Vector2d xy;
  if (!UndistortRadtan(camera, distorted, &xy)) return false;
  *ray = Eigen::Vector3d(xy.x(), xy.y(), 1).normalized();
  return true;
}

}  // namespace hanimcap::calib
