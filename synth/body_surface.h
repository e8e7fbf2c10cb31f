// The body's surface for rendering: a few solids per segment (round cones along the limbs,
// ellipsoids for pelvis, abdomen, chest, head, hands and feet), rigid with their segment, placed
// from the body's landmarks (joint centres and H-Anim sites) so that they follow the subject's
// proportions. The solids are then fitted to the tags: they shrink where a tag's printed square
// would sink into them at rest, down to a floor that keeps the figure human; a tag that a marker
// set puts deeper into its own segment than that is lifted onto the surface (LiftTags), so no tag
// is ever hidden inside its own segment (a real tag is stuck on the skin).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "hanim/body.h"
#include "hanim/pose.h"

namespace hanimcap::synth {

struct Solid {
  enum class Kind { kRoundCone, kEllipsoid };
  Kind kind = Kind::kRoundCone;
  int joint = 0;  // the joint whose segment carries it; geometry in humanoid rest coordinates
  // Round cone: spheres of radius ra at a and rb at b and the cone tangent to both.
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double ra = 0;
  double rb = 0;
  // Ellipsoid: centre, principal axes (the columns of a rotation), semi-axes.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d radii = Eigen::Vector3d::Zero();
  float albedo = 0.4f;  // diffuse reflectance: white paper is 0.85
};

// Signed distance from a point to the surface for round cones; for ellipsoids a value with the
// same sign (negative inside), exact on the surface.
double SolidDistance(const Solid& solid, const Eigen::Vector3d& p);

// A tag's printed square on the body at rest: what must not end up inside the body.
struct TagFootprint {
  int joint = 0;
  hanim::Rigid T_rest_tag;
  double half_extent = 0;  // from the tag's centre to the printed edge, margin included, metres
};

struct BodySurfaceOptions {
  double clearance = 0.0005;  // each printed square stays this far outside the solids at rest, metres
  // A solid shrinks under tags down to this fraction of its size. Beyond it, a tag of another
  // segment (a hip tag under the top of the thigh) is one a real body would cover, and stays
  // covered; a tag of the solid's own segment is lifted (LiftTags).
  double min_fraction = 0.7;
  // Diffuse reflectances (white paper 0.85): skin, shirt (trunk and upper arms), trousers, shoes.
  float skin_albedo = 0.55f;
  float shirt_albedo = 0.42f;
  float trousers_albedo = 0.24f;
  float shoe_albedo = 0.12f;
};

// The solids for `body`. Segments with a shape recipe (those of LOA 1: pelvis, trunk, neck, head,
// upper arm, forearm, hand, thigh, calf, hindfoot, forefoot) get it wherever its landmarks exist;
// every other segment (the vertebrae and fingers of LOA 2 and 3) a round cone along each bone.
std::vector<Solid> MakeBodySurface(const hanim::Body& body, const std::vector<TagFootprint>& tags,
                                   const BodySurfaceOptions& options = {});

// Per tag, how far (metres, along its normal) it must move out to clear the solids of its own
// segment by the clearance; 0 for a tag that sits on or above them.
std::vector<double> LiftTags(const std::vector<Solid>& solids, const std::vector<TagFootprint>& tags,
                             const BodySurfaceOptions& options = {});

}  // namespace hanimcap::synth
