// Per camera, the ray through every pixel corner, found once by inverting calib's lens model, so
// that rendering never inverts it per sample and the image matches calib::ProjectPoint: a sample
// ray inside a pixel is the bilinear blend of its four corner rays (off the exact ray by about
// 1e-4 px for the example rigs' distortion; the tests measure it).
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "calib/camera.h"

namespace hanimcap::synth {

// Bounds in normalised image coordinates (x/z, y/z), of a tile's rays or of an object's projection.
struct NormBox {
  double x0 = -std::numeric_limits<double>::infinity();
  double y0 = -std::numeric_limits<double>::infinity();
  double x1 = std::numeric_limits<double>::infinity();
  double y1 = std::numeric_limits<double>::infinity();

  bool Overlaps(const NormBox& b) const { return x0 <= b.x1 && b.x0 <= x1 && y0 <= b.y1 && b.y0 <= y1; }
  static NormBox Everything() { return {}; }
  // Overlaps nothing; AddPoint grows it.
  static NormBox Empty() {
    const double inf = std::numeric_limits<double>::infinity();
    return {inf, inf, -inf, -inf};
  }
};

// Grows `box` by the projection of a camera-frame point; a point not clearly in front of the
// camera makes the box unbounded (the object may cover any part of the image).
void AddPoint(NormBox* box, const Eigen::Vector3d& p_cam);

struct RayMap {
  static constexpr int kTile = 8;  // pixels per tile edge: the unit of culling

  int width = 0;
  int height = 0;
  // (width + 1) x (height + 1) unit rays in the camera frame; corner (i, j) is the pixel position
  // (i - 0.5, j - 0.5) in OpenCV's convention. NaN where the lens model has no ray.
  std::vector<Eigen::Vector3f> corners;
  int tiles_x = 0;
  int tiles_y = 0;
  std::vector<NormBox> tile_bounds;  // tiles_x * tiles_y, over each tile's corner rays
  // The largest normalised radius of any valid ray: points further off the axis are not imaged
  // (a distortion polynomial can fold such points back into the image; the renderer cannot see
  // them, so the truth must not either).
  double max_radius = 0;

  const Eigen::Vector3f& Corner(int i, int j) const { return corners[static_cast<size_t>(j) * (width + 1) + i]; }
};

// Pinhole-radtan cameras whose whole image border unprojects are inverted by a warm-started
// Newton iteration (fast); anything else pixel by pixel with calib::UnprojectPixel (exact, far
// slower).
RayMap MakeRayMap(const calib::Camera& camera);

// The ray at fraction (fx, fy) in [0, 1]^2 across pixel (px, py) from its top-left corner, not
// normalised (callers that need a unit vector normalise).
inline Eigen::Vector3d InterpolateRay(const RayMap& map, int px, int py, double fx, double fy) {
  const Eigen::Vector3d a = map.Corner(px, py).cast<double>();
  const Eigen::Vector3d b = map.Corner(px + 1, py).cast<double>();
  const Eigen::Vector3d c = map.Corner(px, py + 1).cast<double>();
  const Eigen::Vector3d d = map.Corner(px + 1, py + 1).cast<double>();
  return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
}

}  // namespace hanimcap::synth
