// Marker sets: which AprilTag is stuck where on the body. Each tag sits at an H-Anim site (a
// landmark a person can find on themselves), possibly shifted along the skin, and rides on one
// segment. The file is markers.yaml; DefaultMarkerSet() is the shipped LOA 1 set.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hanim/body.h"
#include "hanim/format_error.h"
#include "hanim/pose.h"

namespace hanimcap::hanim {

// Where one tag is mounted, in humanoid rest coordinates (the default pose).
//
// Tag frame: origin at the centre of the black square, +x to the right and +y up as the tag is
// printed, +z out of the printed face. Corners in apriltag's order, counter-clockwise seen from
// the front: (-1,-1), (1,-1), (1,1), (-1,1) times size/2 (checked against the detector in tests).
struct TagMount {
  std::string family = "tag36h11";
  int id = 0;
  double size = 0.05;                                 // edge of the black square, metres
  std::string site;                                   // the H-Anim site it is placed at (1.1 name)
  std::string segment;                                // the segment (1.1 name) it rides on; empty: the site's segment
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();   // from the site along the skin, metres
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // outward skin normal = the tag's +z
  double rotation = 0;      // about the normal, radians: 0 puts +y toward world up (+z if the normal is vertical)
  double standoff = 0.003;  // from the skin along the normal (mount thickness), metres

  bool operator==(const TagMount&) const = default;
};

struct MarkerSet {
  std::string name;
  std::string description;
  std::vector<TagMount> tags;

  int Find(const std::string& family, int id) const;  // index or -1
  bool operator==(const MarkerSet&) const = default;
};

// A tag resolved on a body: the segment it rides on and its pose in that segment's rest frame.
struct PlacedTag {
  int joint = 0;     // index of the joint whose segment carries the tag
  Rigid T_rest_tag;  // tag frame -> humanoid rest coordinates
  double size = 0;
};

// Resolves every tag on `body` (sites and segments by name at the body's LOA: a segment absent at
// that LOA is replaced by its nearest present ancestor's). Throws std::invalid_argument naming
// the tag for an unknown site or segment, a zero normal, a non-positive size, duplicate ids.
std::vector<PlacedTag> PlaceTags(const Body& body, const MarkerSet& markers);

// The mount that puts a tag at T_rest_tag (tag frame -> humanoid rest coordinates of `body`) through
// PlaceTags on `body`: `nominal`'s family, id, size, site, segment and standoff, with the offset,
// normal (unit) and rotation solved. Subject calibration writes its estimated placements this way.
// Throws std::invalid_argument as PlaceTags does for an unknown site or segment.
TagMount MountForPlacement(const Body& body, const TagMount& nominal, const Rigid& T_rest_tag);

// The four corners in the tag frame, apriltag's order.
std::array<Eigen::Vector3d, 4> TagCornersInTagFrame(double size);

// World corners of a placed tag for the segment transforms of a pose (see SegmentTransforms).
template <typename T>
std::array<Vec3<T>, 4> TagCornersInWorld(const PlacedTag& tag, const std::vector<RigidT<T>>& world) {
  std::array<Vec3<T>, 4> out;
  const auto corners = TagCornersInTagFrame(tag.size);
  for (int k = 0; k < 4; ++k) out[k] = world[tag.joint] * (tag.T_rest_tag * corners[k]).template cast<T>();
  return out;
}

// markers.yaml. Bad content throws FormatError naming the file, the field and the line.
MarkerSet ReadMarkerSet(const std::string& path);
MarkerSet ParseMarkerSet(const std::string& yaml, const std::string& source_name = "<markers>");
std::string MarkerSetToYaml(const MarkerSet& markers);
void WriteMarkerSet(const MarkerSet& markers, const std::string& path);

// The shipped LOA 1 set: tag36h11, 4-6 cm tags, at least two on every limb segment and three or
// more on pelvis, torso and head (docs/MARKERS.md says where to stick each).
MarkerSet DefaultMarkerSet();

}  // namespace hanimcap::hanim
