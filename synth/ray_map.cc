#include "synth/ray_map.h"

#include <algorithm>

#include <Eigen/LU>

namespace hanimcap::synth {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Radial-tangential distortion of a normalised point and its Jacobian (calib's model, written out
// so that Newton's method has an exact derivative).
void DistortRadtan(const std::array<double, 5>& k, double x, double y, double* xd, double* yd, Eigen::Matrix2d* J) {
  const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double dradial = k1 + r2 * (2 * k2 + 3 * r2 * k3);  // d radial / d r2
  *xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  *yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  (*J)(0, 0) = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
  (*J)(0, 1) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
  (*J)(1, 0) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
  (*J)(1, 1) = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
}

// Newton from `xy` (a neighbour's solution) to the normalised point that distorts to `target`;
// the same residual bound as calib::PixelToNormalized (1e-12).
bool SolveRadtan(const std::array<double, 5>& k, const Eigen::Vector2d& target, Eigen::Vector2d* xy) {
  Eigen::Vector2d p = *xy;
  for (int it = 0; it < 20; ++it) {
    double xd, yd;
    Eigen::Matrix2d J;
    DistortRadtan(k, p.x(), p.y(), &xd, &yd, &J);
    const Eigen::Vector2d r(xd - target.x(), yd - target.y());
    if (r.norm() <= 1e-12) {
      *xy = p;
      return true;
    }
    if (!(std::abs(J.determinant()) > 1e-12)) return false;
    p -= J.inverse() * r;
  }
  return false;
}

}  // namespace

void AddPoint(NormBox* box, const Eigen::Vector3d& p) {
  if (!(p.z() > 1e-6)) {
    *box = NormBox::Everything();
    return;
  }
  const double x = p.x() / p.z();
  const double y = p.y() / p.z();
  box->x0 = std::min(box->x0, x);
  box->x1 = std::max(box->x1, x);
  box->y0 = std::min(box->y0, y);
  box->y1 = std::max(box->y1, y);
}

RayMap MakeRayMap(const calib::Camera& camera) {
  RayMap map;
  map.width = camera.width;
  map.height = camera.height;
  const int cw = camera.width + 1;
  const int ch = camera.height + 1;
  map.corners.assign(static_cast<size_t>(cw) * ch, Eigen::Vector3f::Constant(kNaN));

  const auto exact = [&](int i, int j) {
    Eigen::Vector3d ray;
    if (calib::UnprojectPixel(camera, Eigen::Vector2d(i - 0.5, j - 0.5), &ray)) {
      map.corners[static_cast<size_t>(j) * cw + i] = ray.normalized().cast<float>();
      return true;
    }
    return false;
  };

  // The fast path needs the model's validity on the border: inside it, the radtan model is then
  // monotonic along every ray from the principal point (what UnprojectPixel checks).
  bool border_ok = camera.model == calib::CameraModel::kPinholeRadtan;
  for (int i = 0; i < cw && border_ok; ++i) border_ok = exact(i, 0) && exact(i, ch - 1);
  for (int j = 0; j < ch && border_ok; ++j) border_ok = exact(0, j) && exact(cw - 1, j);

  if (border_ok) {
    Eigen::Vector2d row_start(-camera.cx() / camera.fx(), -camera.cy() / camera.fy());
    for (int j = 1; j < ch - 1; ++j) {
      Eigen::Vector2d xy = row_start;
      for (int i = 1; i < cw - 1; ++i) {
        const Eigen::Vector2d target((i - 0.5 - camera.cx()) / camera.fx(), (j - 0.5 - camera.cy()) / camera.fy());
        if (SolveRadtan(camera.distortion, target, &xy)) {
          map.corners[static_cast<size_t>(j) * cw + i] = Eigen::Vector3d(xy.x(), xy.y(), 1).normalized().cast<float>();
        } else {
          exact(i, j);
          xy = target;
        }
        if (i == 1) row_start = xy;
      }
    }
  } else {
    for (int j = 0; j < ch; ++j) {
      for (int i = 0; i < cw; ++i) exact(i, j);
    }
  }

  map.tiles_x = (camera.width + RayMap::kTile - 1) / RayMap::kTile;
  map.tiles_y = (camera.height + RayMap::kTile - 1) / RayMap::kTile;
  map.tile_bounds.assign(static_cast<size_t>(map.tiles_x) * map.tiles_y, NormBox::Empty());
  for (int ty = 0; ty < map.tiles_y; ++ty) {
    for (int tx = 0; tx < map.tiles_x; ++tx) {
      NormBox box = NormBox::Empty();
      const int i1 = std::min(cw - 1, (tx + 1) * RayMap::kTile);
      const int j1 = std::min(ch - 1, (ty + 1) * RayMap::kTile);
      for (int j = ty * RayMap::kTile; j <= j1; ++j) {
        for (int i = tx * RayMap::kTile; i <= i1; ++i) {
          const Eigen::Vector3f& r = map.Corner(i, j);
          if (!std::isfinite(r.x())) continue;
          AddPoint(&box, r.cast<double>());
        }
      }
      map.tile_bounds[static_cast<size_t>(ty) * map.tiles_x + tx] = box;
    }
  }
  for (const Eigen::Vector3f& r : map.corners) {
    if (std::isfinite(r.x()) && r.z() > 0)
      map.max_radius = std::max(map.max_radius, double(r.head<2>().norm() / r.z()));
  }
  return map;
}

}  // namespace hanimcap::synth
