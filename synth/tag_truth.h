// What a camera truly shows of each tag: its corners in pixels (OpenCV's convention, distortion
// applied, apriltag's corner order) and its visibility, the fraction of the black square's area
// that is unoccluded, faces the camera and lies inside the image.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "calib/rig.h"
#include "hanim/pose.h"
#include "synth/figure.h"
#include "synth/ray_map.h"
#include "synth/scene.h"

namespace hanimcap::synth {

struct TagTruth {
  int tag = 0;  // index into Figure::tags
  std::array<Eigen::Vector2d, 4> corners;
  double visibility = 0;  // 0..1
};

struct TruthOptions {
  int visibility_grid = 16;  // the black square is sampled at grid x grid points

  // Throws std::invalid_argument naming the field for a visibility_grid below 1.
  void Check() const;
};

// TagTruth::visibility of tag `tag` (an index into scene.tags) of `scene`, seen from `camera`,
// the black square sampled at grid x grid points.
double TagVisibility(const CameraScene& scene, const calib::RigCamera& camera, const RayMap& map, int tag, int grid);

// Every tag whose four corners lie in front of the camera (others have no pixel corners), for the
// pose whose segment transforms are `world`; `scene` is that pose's view from `camera`.
std::vector<TagTruth> ComputeTagTruth(const Figure& figure, const std::vector<hanim::Rigid>& world,
                                      const calib::RigCamera& camera, const RayMap& map, const CameraScene& scene,
                                      const TruthOptions& options = {});

}  // namespace hanimcap::synth
