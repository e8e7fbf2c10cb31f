// One camera's view of the figure at one pose: the solids and tags moved into the camera frame,
// each with the bounds of its projection (for culling), and the ray tracing and shading that the
// image and the truth share, so both see exactly the same occlusions.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "calib/rig.h"
#include "hanim/pose.h"
#include "synth/body_surface.h"
#include "synth/figure.h"
#include "synth/intersect.h"
#include "synth/ray_map.h"
#include "synth/room.h"
#include "synth/tag_pattern.h"

namespace hanimcap::synth {

// Reflectances of the printed tags (the body's are in BodySurfaceOptions).
struct TagMaterials {
  float paper = 0.85f;   // white paper
  float ink = 0.04f;     // black toner
  float backing = 0.5f;  // the back of a tag (its card or holder)
};

struct SolidView {
  Solid::Kind kind = Solid::Kind::kRoundCone;
  Eigen::Vector3d a, b;  // round cone, camera frame
  double ra = 0, rb = 0;
  Eigen::Vector3d center;  // ellipsoid, camera frame
  Eigen::Matrix3d axes;
  Eigen::Vector3d radii;
  float albedo = 0;
  NormBox box;
};

struct TagView {
  int tag = 0;  // index into Figure::tags
  const TagPattern* pattern = nullptr;
  double half_size = 0;    // half the black square's edge
  Eigen::Vector3d origin;  // the tag frame in the camera frame
  Eigen::Vector3d ex, ey, ez;
  NormBox box;
};

// A flat card without print, e.g. the paper of a calibration board around its tags: paper on
// its face (+z), the backing on its back.
struct CardView {
  Eigen::Vector3d origin;  // the card's centre in the camera frame
  Eigen::Vector3d ex, ey, ez;
  double half_x = 0, half_y = 0;  // metres
  NormBox box;
};

struct CameraScene {
  std::vector<SolidView> solids;
  std::vector<TagView> tags;
  std::vector<CardView> cards;
  Eigen::Vector3d to_light_cam;  // the key light's direction in the camera frame
  Lighting lighting;
  TagMaterials materials;

  int num_objects() const { return static_cast<int>(solids.size() + tags.size() + cards.size()); }
};

// `world` are the segment transforms of the pose (hanim::SegmentTransforms).
CameraScene MakeCameraScene(const Figure& figure, const std::vector<hanim::Rigid>& world,
                            const calib::RigCamera& camera, const Lighting& lighting,
                            const TagMaterials& materials = {});

// Tag `tag` printed with `pattern`, its frame at `origin` with axes `R` (columns x, y, z) in the
// camera frame.
TagView MakeTagView(int tag, const TagPattern& pattern, double half_size, const Eigen::Vector3d& origin,
                    const Eigen::Matrix3d& R);

// The card of the given size (centred on the origin of the card frame) seen from `camera`.
CardView MakeCardView(const Eigen::Isometry3d& T_world_card, double half_x, double half_y,
                      const calib::RigCamera& camera);

// Objects are numbered solids first, then tags, then cards. A region tells apart what may not
// share one pixel's shading: a tag's cells, the solids.
struct Hit {
  double t = kMiss;  // along the unit ray from the camera centre
  int object = -1;
  uint32_t region = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // solids: outward
  bool white = false;                                // tags: the cell is white paper
  bool front = false;                                // tags and cards: the ray meets the printed face
};

// The nearest hit along the unit ray `d` from the camera centre among the listed objects.
Hit Trace(const CameraScene& scene, const Eigen::Vector3d& d, const int* objects, int count);
// Radiance of a hit (1 = white paper facing the light); `hit.object` must be >= 0.
float Shade(const CameraScene& scene, const Hit& hit);

// Whether a listed object other than `skip` (the object p lies on) is hit on the way from the
// camera centre to the camera-frame point p.
bool Occluded(const CameraScene& scene, const Eigen::Vector3d& p, const int* objects, int count, int skip);

}  // namespace hanimcap::synth
