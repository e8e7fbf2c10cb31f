// Image formation: radiance per pixel for the room (once per camera) and for the figure in front
// of it (per frame). Work is bounded by culling: the image is cut into tiles and each tile traces
// only the objects whose projected bounds overlap it; tiles the figure misses copy the room.
//
// Anti-aliasing: each pixel's four corner rays are traced first; a pixel whose corners all see
// the same region (one tag cell, one solid, or only the room) is shaded once at its centre, any
// other pixel is the average of RasterOptions::edge_samples rays. Regions are convex (tag cells),
// so a pixel whose corners agree lies inside one, unless something smaller than a pixel pokes in.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "calib/rig.h"
#include "synth/ray_map.h"
#include "synth/room.h"
#include "synth/scene.h"

namespace hanimcap::synth {

struct RasterOptions {
  // Samples for a pixel an edge crosses, on a rank-1 lattice: every sample has its own row and
  // its own column of an N x N grid, so an edge at any angle changes the pixel in steps of 1/N (a
  // plain 4 x 4 grid would give steps of 1/4 for edges along the pixel rows). An edge along the
  // rows or columns is then off by up to 1/(2N) px along its whole length: 32 samples keep that
  // at 0.016 px (16 would allow 0.031), at a small cost per image.
  int edge_samples = 32;

  // Throws std::invalid_argument naming the field for edge_samples below 1.
  void Check() const;
};

// Sample offsets within a pixel, in [0, 1)^2 from its top-left corner: the rank-1 lattice of n
// points whose generator spreads them furthest apart.
std::vector<Eigen::Vector2d> PixelSamples(int n);

// The room as `camera` sees it, width * height radiances, row-major.
std::vector<float> RenderRoom(const RayMap& map, const calib::RigCamera& camera, const Room& room,
                              const RasterOptions& options = {});

// The figure of `scene` over `background` (from RenderRoom) into `image` (resized to width * height).
void RenderScene(const RayMap& map, const std::vector<float>& background, const CameraScene& scene,
                 const RasterOptions& options, std::vector<float>* image);

}  // namespace hanimcap::synth
