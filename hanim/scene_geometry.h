// What the X3D and VRML scene writers share: the shapes drawn for each segment and site, the names
// and the viewpoint, the animation data derived from a Motion, and how numbers are printed. The
// writers only add their encoding's syntax around these.
#pragma once

#include <ostream>
#include <set>

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hanim/body.h"
#include "hanim/motion.h"
#include "hanim/pose.h"
#include "hanim/scene_writer.h"

namespace hanimcap::hanim::scene {

// ---- Numbers ----------------------------------------------------------------------------------
// Both encodings read the same number and MF list syntax, so these strings go into either.

// The shortest text that reads back as exactly `v` (joint centres, site positions, keys, times).
// "-0" is printed as "0". Throws std::invalid_argument for a non-finite value: no silent NaN.
std::string Exact(double v);
std::string Exact(const Eigen::Vector3d& v);  // "x y z"

// Ten significant digits: a rotation angle below 10 rad keeps an error under 1e-9 rad, and drawn
// geometry does not need more. Throws like Exact().
std::string Rounded(double v);
std::string Rounded(const Eigen::Vector3d& v);

// "x y z angle": unit axis and angle in [0, pi], Rounded(); "0 0 1 0" for the identity.
std::string AxisAngle(const Eigen::Quaterniond& q);

// ---- Names ------------------------------------------------------------------------------------

// `name` with every character other than a letter, digit, '_' or '-' replaced by '_', and a '_'
// put in front of a leading digit or '-', so that it is both an XML ID and a VRML identifier.
// An empty name becomes "humanoid".
std::string SafeName(std::string_view name);
// The DEF name of a node of the humanoid: "<humanoid>_<node>".
std::string DefName(const SceneOptions& options, std::string_view node);

// A quoted string with '"' and '\' escaped, as both X3D MFString and VRML SFString/MFString want.
std::string Quote(std::string_view s);
// Quoted strings separated by spaces: the value of an MFString field.
std::string MfString(const std::vector<std::string>& strings);

// The humanoid's info strings: options.info, then the defaults ("height=...") whose key
// options.info does not already give.
std::vector<std::string> HumanoidInfo(const Body& body, const SceneOptions& options);

// ---- Shapes -----------------------------------------------------------------------------------

// Each finish is one shared Appearance in a file (DEF'd where first used, then USE'd).
enum class Finish { kBoneCentre, kBoneLeft, kBoneRight, kJoint, kSite };
const char* FinishName(Finish finish);        // "BoneLeft", ... (a DEF name suffix)
Eigen::Vector3d DiffuseColor(Finish finish);  // RGB in [0, 1]

// A sphere, or a cylinder along its local +Y axis (the axis of the X3D / VRML Cylinder), placed by
// a Transform: p_segment = rotation * p + translation.
struct Primitive {
  enum Kind { kSphere, kCylinder } kind = kSphere;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  double radius = 0;
  double height = 0;  // cylinders only
  Finish finish = Finish::kJoint;
};

// The geometry of the segment moved by `joint`, in humanoid coordinates at rest (the frame of
// segment geometry in a 'BASIC' skeleton): a bone from the joint centre to each child's centre,
// or for a segment without children to its farthest site, and a sphere on the joint centre. Left
// and right bones (1.1 names "l_..." / "r_...") get their own finish so a viewer can tell them
// apart.
std::vector<Primitive> SegmentShapes(const Body& body, int joint);

// The marker drawn for a site, in the site's own frame (the Site node carries the translation).
Primitive SiteMarker();

// A viewpoint in front of the humanoid (+Z) looking back along -Z at its rest bounding box.
struct View {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // centre of rotation for examining viewers
  double field_of_view = 0.7854;                     // radians, the X3D / VRML default
};
View FrontView(const Body& body);

// ---- Animation --------------------------------------------------------------------------------

// Throws std::invalid_argument (via CheckMotion) if `motion` is non-null and does not fit the
// body's skeleton.
void CheckSceneMotion(const Body& body, const Motion* motion);

// True for a rotation closer than 1e-12 rad to the identity, which a file may leave out.
bool IsIdentity(const Eigen::Quaterniond& q);

// The pose a file shows before or without animation: frame 0 of the motion, or the default pose
// if there is no motion or it has no frames.
Pose StillPose(const Body& body, const Motion* motion);

// The TimeSensor and interpolator data for a motion. Interpolation needs two frames or more, so a
// shorter motion gives empty keys: the writers then show the still pose only.
struct Animation {
  double cycle_interval = 0;     // seconds from the first frame to the last
  std::vector<double> keys;      // per frame, its time normalised to [0, 1]
  std::vector<int> joints;       // joints whose rotation is not the identity in some frame
  bool root_translates = false;  // the root translation is not zero in some frame
};
Animation MakeAnimation(const Motion& motion);

// MF values for the interpolators: the keys, the AxisAngle() of `joint` in every frame, and the
// root translation (Exact()) in every frame, frames separated by ", ".
std::string Keys(const Animation& animation);
std::string RotationKeyValues(const Motion& motion, int joint);
std::string TranslationKeyValues(const Motion& motion);

// What a scene writer carries while it walks the humanoid: the same for X3D and VRML.
struct WriterState {
  std::ostream& out;
  const Body& body;
  const Motion* motion;
  const SceneOptions& options;
  Pose still;                // the pose written into the joints' fields
  std::set<Finish> defined;  // appearances already DEF'd
};

// Indentation for nesting depth `depth` (two spaces a level).
inline std::string Pad(int depth) { return std::string(2 * depth, ' '); }

}  // namespace hanimcap::hanim::scene
