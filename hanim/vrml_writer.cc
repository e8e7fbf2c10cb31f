// VRML97 encoding of a humanoid with the H-Anim 1.1 PROTOs and names, see scene_writer.h.
// Geometry, names, numbers and animation data come from scene_geometry.h; this file adds the
// VRML syntax.
#include <ostream>
#include <set>
#include <string>

#include "hanim/scene_geometry.h"
#include "hanim/scene_writer.h"

namespace hanimcap::hanim {
namespace {

using scene::DefName;
using scene::Exact;
using scene::Quote;

// The node interfaces of the H-Anim 1.1 specification, each mapped onto the VRML97 node that
// implements it: Joint, Site and Humanoid are Transforms, Segment a Group, Displacer data only.
constexpr const char* kProtos = R"(PROTO Joint [
  exposedField SFVec3f    center           0 0 0
  exposedField MFNode     children         []
  exposedField MFFloat    llimit           []
  exposedField SFRotation limitOrientation 0 0 1 0
  exposedField SFString   name             ""
  exposedField SFRotation rotation         0 0 1 0
  exposedField SFVec3f    scale            1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField MFFloat    stiffness        [0 0 0]
  exposedField SFVec3f    translation      0 0 0
  exposedField MFFloat    ulimit           []
  exposedField MFNode     displacers       []
]
{
  Transform {
    center           IS center
    children         IS children
    rotation         IS rotation
    scale            IS scale
    scaleOrientation IS scaleOrientation
    translation      IS translation
  }
}

PROTO Segment [
  field        SFVec3f  bboxCenter       0 0 0
  field        SFVec3f  bboxSize         -1 -1 -1
  exposedField SFVec3f  centerOfMass     0 0 0
  exposedField MFNode   children         []
  exposedField SFNode   coord            NULL
  exposedField MFNode   displacers       []
  exposedField SFFloat  mass             0
  exposedField MFFloat  momentsOfInertia [0 0 0 0 0 0 0 0 0]
  exposedField SFString name             ""
  eventIn      MFNode   addChildren
  eventIn      MFNode   removeChildren
]
{
  Group {
    addChildren    IS addChildren
    bboxCenter     IS bboxCenter
    bboxSize       IS bboxSize
    children       IS children
    removeChildren IS removeChildren
  }
}

PROTO Site [
  eventIn      MFNode     addChildren
  eventIn      MFNode     removeChildren
  exposedField MFNode     children         []
  exposedField SFString   name             ""
  exposedField SFVec3f    center           0 0 0
  exposedField SFRotation rotation         0 0 1 0
  exposedField SFVec3f    scale            1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField SFVec3f    translation      0 0 0
  field        SFVec3f    bboxCenter       0 0 0
  field        SFVec3f    bboxSize         -1 -1 -1
]
{
  Transform {
    addChildren      IS addChildren
    bboxCenter       IS bboxCenter
    bboxSize         IS bboxSize
    center           IS center
    children         IS children
    removeChildren   IS removeChildren
    rotation         IS rotation
    scale            IS scale
    scaleOrientation IS scaleOrientation
    translation      IS translation
  }
}

PROTO Displacer [
  exposedField MFInt32  coordIndex    []
  exposedField MFVec3f  displacements []
  exposedField SFString name          ""
]
{
  WorldInfo {}
}

PROTO Humanoid [
  field        SFVec3f    bboxCenter       0 0 0
  field        SFVec3f    bboxSize         -1 -1 -1
  exposedField SFVec3f    center           0 0 0
  exposedField MFNode     humanoidBody     []
  exposedField MFString   info             []
  exposedField MFNode     joints           []
  exposedField SFString   name             ""
  exposedField SFRotation rotation         0 0 1 0
  exposedField SFVec3f    scale            1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField MFNode     segments         []
  exposedField MFNode     sites            []
  exposedField SFVec3f    translation      0 0 0
  exposedField SFString   version          "1.1"
  exposedField MFNode     viewpoints       []
]
{
  Transform {
    bboxCenter       IS bboxCenter
    bboxSize         IS bboxSize
    center           IS center
    rotation         IS rotation
    scale            IS scale
    scaleOrientation IS scaleOrientation
    translation      IS translation
    children [
      Group { children IS viewpoints }
      Group { children IS humanoidBody }
    ]
  }
}
)";

using VrmlScene = scene::WriterState;
using scene::Pad;

void WriteAppearance(VrmlScene& s, scene::Finish finish, int depth) {
  const std::string def = DefName(s.options, scene::FinishName(finish));
  if (!s.defined.insert(finish).second) {
    s.out << Pad(depth) << "appearance USE " << def << "\n";
    return;
  }
  s.out << Pad(depth) << "appearance DEF " << def << " Appearance {\n"
        << Pad(depth + 1) << "material Material { diffuseColor " << scene::Rounded(scene::DiffuseColor(finish))
        << " }\n"
        << Pad(depth) << "}\n";
}

void WritePrimitive(VrmlScene& s, const scene::Primitive& p, int depth) {
  const bool placed = p.translation != Eigen::Vector3d::Zero() || !scene::IsIdentity(p.rotation);
  if (placed) {
    s.out << Pad(depth) << "Transform {\n" << Pad(depth + 1) << "translation " << scene::Rounded(p.translation) << "\n";
    if (!scene::IsIdentity(p.rotation)) s.out << Pad(depth + 1) << "rotation " << scene::AxisAngle(p.rotation) << "\n";
    s.out << Pad(depth + 1) << "children [\n";
    depth += 2;
  }
  s.out << Pad(depth) << "Shape {\n";
  WriteAppearance(s, p.finish, depth + 1);
  if (p.kind == scene::Primitive::kCylinder) {
    s.out << Pad(depth + 1) << "geometry Cylinder { radius " << scene::Rounded(p.radius) << " height "
          << scene::Rounded(p.height) << " }\n";
  } else {
    s.out << Pad(depth + 1) << "geometry Sphere { radius " << scene::Rounded(p.radius) << " }\n";
  }
  s.out << Pad(depth) << "}\n";
  if (placed) s.out << Pad(depth - 1) << "]\n" << Pad(depth - 2) << "}\n";
}

void WriteSite(VrmlScene& s, int site, int depth) {
  const std::string& name = s.body.skeleton().sites()[site].name;
  s.out << Pad(depth) << "DEF " << DefName(s.options, name) << " Site {\n"
        << Pad(depth + 1) << "name " << Quote(name) << "\n"
        << Pad(depth + 1) << "translation " << Exact(s.body.site(site)) << "\n";
  if (s.options.site_markers) {
    s.out << Pad(depth + 1) << "children [\n";
    WritePrimitive(s, scene::SiteMarker(), depth + 2);
    s.out << Pad(depth + 1) << "]\n";
  }
  s.out << Pad(depth) << "}\n";
}

void WriteSegment(VrmlScene& s, int joint, int depth) {
  const Skeleton& skeleton = s.body.skeleton();
  const std::string& name = skeleton.joints()[joint].segment;
  s.out << Pad(depth) << "DEF " << DefName(s.options, name) << " Segment {\n"
        << Pad(depth + 1) << "name " << Quote(name) << "\n";
  if (s.options.segment_geometry || !skeleton.SitesOf(joint).empty()) {
    s.out << Pad(depth + 1) << "children [\n";
    if (s.options.segment_geometry) {
      for (const scene::Primitive& p : scene::SegmentShapes(s.body, joint)) WritePrimitive(s, p, depth + 2);
    }
    for (int site : skeleton.SitesOf(joint)) WriteSite(s, site, depth + 2);
    s.out << Pad(depth + 1) << "]\n";
  }
  s.out << Pad(depth) << "}\n";
}

void WriteJoint(VrmlScene& s, int j, int depth) {
  const Skeleton& skeleton = s.body.skeleton();
  const Joint& joint = skeleton.joints()[j];
  s.out << Pad(depth) << "DEF " << DefName(s.options, joint.name) << " Joint {\n"
        << Pad(depth + 1) << "name " << Quote(joint.name) << "\n"
        << Pad(depth + 1) << "center " << Exact(s.body.center(j)) << "\n";
  if (!scene::IsIdentity(s.still.rotations[j])) {
    s.out << Pad(depth + 1) << "rotation " << scene::AxisAngle(s.still.rotations[j]) << "\n";
  }
  if (joint.parent < 0 && s.still.root_translation != Eigen::Vector3d::Zero()) {
    s.out << Pad(depth + 1) << "translation " << Exact(s.still.root_translation) << "\n";
  }
  s.out << Pad(depth + 1) << "children [\n";
  WriteSegment(s, j, depth + 2);
  for (int child : skeleton.Children(j)) WriteJoint(s, child, depth + 2);
  s.out << Pad(depth + 1) << "]\n" << Pad(depth) << "}\n";
}

// One of the Humanoid's flat lists of every joint, segment or site (1.1 names), as USEs.
void WriteUseList(VrmlScene& s, const char* field, const std::vector<std::string>& names, int depth) {
  s.out << Pad(depth) << field << " [\n";
  for (const std::string& n : names) s.out << Pad(depth + 1) << "USE " << DefName(s.options, n) << "\n";
  s.out << Pad(depth) << "]\n";
}

void WriteHumanoid(VrmlScene& s, int depth) {
  const Skeleton& skeleton = s.body.skeleton();
  const std::string name = scene::SafeName(s.options.humanoid_name);
  s.out << Pad(depth) << "DEF " << name << " Humanoid {\n"
        << Pad(depth + 1) << "name " << Quote(name) << "\n"
        << Pad(depth + 1) << "version \"1.1\"\n"
        << Pad(depth + 1) << "info [ " << scene::MfString(scene::HumanoidInfo(s.body, s.options)) << " ]\n"
        << Pad(depth + 1) << "humanoidBody [\n";
  WriteJoint(s, 0, depth + 2);
  s.out << Pad(depth + 1) << "]\n";
  std::vector<std::string> joints, segments, sites;
  for (const Joint& j : skeleton.joints()) {
    joints.push_back(j.name);
    segments.push_back(j.segment);
  }
  for (const Site& site : skeleton.sites()) sites.push_back(site.name);
  WriteUseList(s, "joints", joints, depth + 1);
  WriteUseList(s, "segments", segments, depth + 1);
  WriteUseList(s, "sites", sites, depth + 1);
  s.out << Pad(depth) << "}\n";
}

void WriteRoute(VrmlScene& s, const std::string& from, const char* from_field, const std::string& to,
                const char* to_field) {
  s.out << "ROUTE " << from << "." << from_field << " TO " << to << "." << to_field << "\n";
}

// One TimeSensor driving an interpolator per moving joint (and the root translation).
void WriteInterpolators(VrmlScene& s) {
  if (s.motion == nullptr) return;
  const scene::Animation a = scene::MakeAnimation(*s.motion);
  if (a.keys.empty()) return;
  const auto& joints = s.body.skeleton().joints();
  const std::string clock = DefName(s.options, "Clock");
  const std::string keys = scene::Keys(a);
  s.out << "DEF " << clock << " TimeSensor { cycleInterval " << Exact(a.cycle_interval) << " loop "
        << (s.options.loop ? "TRUE" : "FALSE") << " }\n";
  for (int j : a.joints) {
    const std::string interpolator = DefName(s.options, joints[j].name + "_RotationInterpolator");
    s.out << "DEF " << interpolator << " OrientationInterpolator {\n"
          << "  key [ " << keys << " ]\n"
          << "  keyValue [ " << scene::RotationKeyValues(*s.motion, j) << " ]\n"
          << "}\n";
    WriteRoute(s, clock, "fraction_changed", interpolator, "set_fraction");
    WriteRoute(s, interpolator, "value_changed", DefName(s.options, joints[j].name), "set_rotation");
  }
  if (a.root_translates) {
    const std::string interpolator = DefName(s.options, joints[0].name + "_TranslationInterpolator");
    s.out << "DEF " << interpolator << " PositionInterpolator {\n"
          << "  key [ " << keys << " ]\n"
          << "  keyValue [ " << scene::TranslationKeyValues(*s.motion) << " ]\n"
          << "}\n";
    WriteRoute(s, clock, "fraction_changed", interpolator, "set_fraction");
    WriteRoute(s, interpolator, "value_changed", DefName(s.options, joints[0].name), "set_translation");
  }
}

}  // namespace

void WriteVrml(std::ostream& out, const Body& body, const Motion* motion, const SceneOptions& options) {
  scene::CheckSceneMotion(body, motion);
  VrmlScene s{out, body, motion, options, scene::StillPose(body, motion), {}};
  const scene::View view = scene::FrontView(body);
  out << "#VRML V2.0 utf8\n"
      << "# An H-Anim 1.1 humanoid written by hanimcap\n\n"
      << kProtos << "\n"
      << "WorldInfo { title " << Quote(options.humanoid_name) << " info [ \"generator=hanimcap\" ] }\n"
      << "NavigationInfo { type [ \"EXAMINE\" \"ANY\" ] }\n"
      << "Background { skyColor [ 0.2 0.22 0.26 ] }\n"
      << "DirectionalLight { direction -0.4 -0.6 -0.7 intensity 0.5 }\n"
      << "Viewpoint { description \"Front\" position " << scene::Rounded(view.position) << " fieldOfView "
      << scene::Rounded(view.field_of_view) << " }\n";
  WriteHumanoid(s, 0);
  WriteInterpolators(s);
}

}  // namespace hanimcap::hanim
