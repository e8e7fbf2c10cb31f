// The shipped LOA 1 marker set (docs/MARKERS.md shows where each tag goes on a person).
//
// Tags go where a person can find the spot on themselves (an H-Anim landmark) and where skin
// and clothing move least with the bone: the bony landmarks of the pelvis, the shin, the ankles,
// the back of the hand, the skull. Limb tags sit on the outside and front of each limb so that
// cameras around the subject see two or more of them in most poses; the trunk has tags on front,
// back and sides. Sizes: 6 cm on trunk and thighs, 5 cm on head, arms and calves, 4 cm on hands
// and feet. The sacrum (the root's own segment) carries none: at LOA 1 it has no extent of its
// own, its pose is the root's, and the pelvis and torso tags fix it.
#include <cmath>

#include "hanim/markers.h"

namespace hanimcap::hanim {
namespace {

struct Spot {
  const char* site;        // left-side name (or midline)
  const char* segment;     // left-side name; "" = the site's own segment
  Eigen::Vector3d offset;  // along the skin from the site, for the left side
  Eigen::Vector3d normal;  // for the left side
  double size;
};

// Trunk and head: midline or explicitly sided spots, listed once.
const Spot kMidline[] = {
    {"sellion", "", {0, 0.045, -0.005}, {0, 0.35, 1}, 0.05},           // forehead
    {"l_tragion", "", {0, 0.045, 0}, {1, 0.15, 0}, 0.05},              // above the left ear
    {"r_tragion", "", {0, 0.045, 0}, {-1, 0.15, 0}, 0.05},             // above the right ear
    {"nuchale", "", {0, 0.06, -0.005}, {0, 0.25, -1}, 0.05},           // back of the head
    {"skull_tip", "", {0, 0, 0}, {0, 1, 0}, 0.05},                     // crown
    {"suprasternale", "", {0, -0.06, 0.025}, {0, 0.2, 1}, 0.06},       // upper chest
    {"substernale", "", {0, 0.01, 0}, {0, 0, 1}, 0.06},                // lower end of the breastbone
    {"navel", "", {0, 0.02, 0}, {0, 0, 1}, 0.06},                      // belly
    {"cervicale", "", {0, -0.07, -0.005}, {0, 0.15, -1}, 0.06},        // between the shoulder blades
    {"rib10_midspine", "", {0, 0.02, 0}, {0, 0, -1}, 0.06},            // middle of the back
    {"waist_preferred_post", "", {0, -0.01, 0}, {0, -0.1, -1}, 0.06},  // small of the back
    {"l_rib10", "", {0.015, 0, -0.05}, {1, 0, 0.35}, 0.06},            // left flank
    {"r_rib10", "", {-0.015, 0, -0.05}, {-1, 0, 0.35}, 0.06},          // right flank
    {"l_asis", "", {0, -0.01, 0}, {0.35, 0, 1}, 0.06},                 // left hip bone, front
    {"r_asis", "", {0, -0.01, 0}, {-0.35, 0, 1}, 0.06},                // right hip bone, front
    {"l_psis", "", {0, -0.02, 0}, {0.3, 0, -1}, 0.06},                 // left dimple of the back
    {"r_psis", "", {0, -0.02, 0}, {-0.3, 0, -1}, 0.06},                // right dimple of the back
    {"l_iliocristale", "", {0, -0.03, 0}, {1, 0, 0}, 0.06},            // left hip, side
    {"r_iliocristale", "", {0, -0.03, 0}, {-1, 0, 0}, 0.06},           // right hip, side
};

// Limbs: given for the left side, mirrored for the right.
const Spot kLimb[] = {
    {"l_trochanterion", "l_thigh", {0, -0.13, 0}, {1, 0, 0.1}, 0.06},             // outer thigh, upper
    {"l_femoral_lateral_epicn", "", {-0.01, 0.16, 0.05}, {0.5, 0, 1}, 0.06},      // front of the thigh
    {"l_knee_crease", "", {0, 0.18, -0.03}, {0.2, 0, -1}, 0.05},                  // back of the thigh
    {"l_lateral_malleolus", "l_calf", {0.006, 0.24, 0.03}, {1, 0, 0.2}, 0.05},    // outer shin
    {"l_femoral_medial_epicn", "l_calf", {0.035, -0.16, 0.03}, {0, 0, 1}, 0.05},  // front of the shin
    {"l_knee_crease", "l_calf", {0, -0.16, -0.03}, {0, 0, -1}, 0.05},             // calf
    {"l_lateral_malleolus", "", {0.005, 0.01, 0}, {1, 0, 0}, 0.04},               // outer ankle
    {"l_calcaneous_post", "", {0, 0.04, 0}, {0, 0.1, -1}, 0.04},                  // heel
    {"l_medial_malleolus", "", {-0.005, 0.01, 0}, {-1, 0, 0}, 0.04},              // inner ankle
    {"l_digit2", "", {0, 0.037, -0.045}, {0, 1, 0.25}, 0.04},                     // top of the forefoot
    {"l_metatarsal_pha5", "", {0.003, 0.022, -0.01}, {1, 0.2, 0}, 0.04},          // outer edge of the foot
    {"l_humeral_lateral_epicn", "", {0, 0.14, 0}, {1, 0, 0}, 0.05},               // outer upper arm
    {"l_humeral_lateral_epicn", "", {-0.025, 0.12, 0.095}, {0.3, 0, 1}, 0.05},    // front of the upper arm
    {"l_humeral_lateral_epicn", "", {-0.025, 0.15, 0.01}, {0.3, 0, -1}, 0.05},    // back of the upper arm
    {"l_radiale", "", {0.001, -0.08, 0}, {1, 0, 0}, 0.05},                        // outer forearm
    {"l_olecranon", "", {0, -0.09, 0.01}, {0, 0, -1}, 0.05},                      // back of the forearm
    {"l_radial_styloid", "", {-0.01, 0.07, 0.025}, {0.2, 0, 1}, 0.05},  // front of the forearm, near the wrist
    {"l_metacarpal_pha2", "", {0.012, 0.005, -0.04}, {1, 0, 0}, 0.04},  // back of the hand
    {"l_metacarpal_pha2", "", {-0.01, 0.01, 0.012}, {0, 0, 1}, 0.04},   // thumb side of the hand
};

std::string RightName(const char* name) {
  const std::string n = name;
  return n.rfind("l_", 0) == 0 ? "r_" + n.substr(2) : n;
}

Eigen::Vector3d Mirror(const Eigen::Vector3d& v) { return {-v.x(), v.y(), v.z()}; }

}  // namespace

MarkerSet DefaultMarkerSet() {
  MarkerSet m;
  m.name = "default-loa1";
  int id = 0;
  const auto add = [&](const std::string& site, const std::string& segment, const Eigen::Vector3d& offset,
                       const Eigen::Vector3d& normal, double size) {
    TagMount t;
    t.id = id++;
    t.size = size;
    t.site = site;
    t.segment = segment;
    t.offset = offset;
    t.normal = normal.normalized();
    m.tags.push_back(t);
  };
  for (const Spot& s : kMidline) add(s.site, s.segment, s.offset, s.normal, s.size);
  for (const Spot& s : kLimb) add(s.site, s.segment, s.offset, s.normal, s.size);
  for (const Spot& s : kLimb) add(RightName(s.site), RightName(s.segment), Mirror(s.offset), Mirror(s.normal), s.size);
  m.description = "hanimcap's LOA 1 set: " + std::to_string(m.tags.size()) + " tag36h11 tags, ids 0-" +
                  std::to_string(m.tags.size() - 1) + " (docs/MARKERS.md)";
  return m;
}

}  // namespace hanimcap::hanim
