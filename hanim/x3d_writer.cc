// X3D 4.0 XML encoding of a humanoid (HAnim 2.0 names), see scene_writer.h. Geometry, names,
// numbers and animation data come from scene_geometry.h; this file adds the XML syntax.
#include <numbers>
#include <ostream>
#include <set>
#include <string>
#include <string_view>

#include "hanim/rotation.h"
#include "hanim/scene_geometry.h"
#include "hanim/scene_writer.h"
#include "util/xml.h"

namespace hanimcap::hanim {
namespace {

using scene::DefName;
using scene::Exact;

// The Euler order of the HAnimMotion rotation channels: BVH's usual ZXY. X_ITE composes channels
// in the order listed (R = Rz * Rx * Ry here), which is hanim::FromEuler's convention.
const EulerOrder kMotionOrder{{2, 0, 1}};

using X3dScene = scene::WriterState;
using scene::Pad;

void WriteAppearance(X3dScene& s, scene::Finish finish, int depth) {
  const std::string def = DefName(s.options, scene::FinishName(finish));
  if (!s.defined.insert(finish).second) {
    s.out << Pad(depth) << "<Appearance USE='" << def << "'/>\n";
    return;
  }
  s.out << Pad(depth) << "<Appearance DEF='" << def << "'>\n"
        << Pad(depth + 1) << "<Material diffuseColor='" << scene::Rounded(scene::DiffuseColor(finish)) << "'/>\n"
        << Pad(depth) << "</Appearance>\n";
}

void WritePrimitive(X3dScene& s, const scene::Primitive& p, int depth) {
  const bool placed = p.translation != Eigen::Vector3d::Zero() || !scene::IsIdentity(p.rotation);
  if (placed) {
    s.out << Pad(depth) << "<Transform translation='" << scene::Rounded(p.translation) << "'";
    if (!scene::IsIdentity(p.rotation)) s.out << " rotation='" << scene::AxisAngle(p.rotation) << "'";
    s.out << ">\n";
    ++depth;
  }
  s.out << Pad(depth) << "<Shape>\n";
  WriteAppearance(s, p.finish, depth + 1);
  if (p.kind == scene::Primitive::kCylinder) {
    s.out << Pad(depth + 1) << "<Cylinder radius='" << scene::Rounded(p.radius) << "' height='"
          << scene::Rounded(p.height) << "'/>\n";
  } else {
    s.out << Pad(depth + 1) << "<Sphere radius='" << scene::Rounded(p.radius) << "'/>\n";
  }
  s.out << Pad(depth) << "</Shape>\n";
  if (placed) s.out << Pad(depth - 1) << "</Transform>\n";
}

void WriteSite(X3dScene& s, int site, int depth) {
  const std::string& name = s.body.skeleton().sites()[site].name2;
  s.out << Pad(depth) << "<HAnimSite DEF='" << DefName(s.options, name) << "' name='" << util::EscapeXml(name)
        << "' translation='" << Exact(s.body.site(site)) << "'";
  if (!s.options.site_markers) {
    s.out << "/>\n";
    return;
  }
  s.out << ">\n";
  WritePrimitive(s, scene::SiteMarker(), depth + 1);
  s.out << Pad(depth) << "</HAnimSite>\n";
}

void WriteSegment(X3dScene& s, int joint, int depth) {
  const Skeleton& skeleton = s.body.skeleton();
  const std::string& name = skeleton.joints()[joint].segment2;
  s.out << Pad(depth) << "<HAnimSegment DEF='" << DefName(s.options, name) << "' name='" << util::EscapeXml(name)
        << "'";
  if (!s.options.segment_geometry && skeleton.SitesOf(joint).empty()) {
    s.out << "/>\n";
    return;
  }
  s.out << ">\n";
  if (s.options.segment_geometry) {
    for (const scene::Primitive& p : scene::SegmentShapes(s.body, joint)) WritePrimitive(s, p, depth + 1);
  }
  for (int site : skeleton.SitesOf(joint)) WriteSite(s, site, depth + 1);
  s.out << Pad(depth) << "</HAnimSegment>\n";
}

void WriteJoint(X3dScene& s, int j, int depth) {
  const Skeleton& skeleton = s.body.skeleton();
  const Joint& joint = skeleton.joints()[j];
  s.out << Pad(depth) << "<HAnimJoint DEF='" << DefName(s.options, joint.name2) << "' name='"
        << util::EscapeXml(joint.name2) << "' center='" << Exact(s.body.center(j)) << "'";
  if (!scene::IsIdentity(s.still.rotations[j])) s.out << " rotation='" << scene::AxisAngle(s.still.rotations[j]) << "'";
  if (joint.parent < 0) {
    if (s.still.root_translation != Eigen::Vector3d::Zero()) {
      s.out << " translation='" << Exact(s.still.root_translation) << "'";
    }
    s.out << " containerField='skeleton'";
  }
  s.out << ">\n";
  WriteSegment(s, j, depth + 1);
  for (int child : skeleton.Children(j)) WriteJoint(s, child, depth + 1);
  s.out << Pad(depth) << "</HAnimJoint>\n";
}

// The flat lists a viewer uses to find every joint, segment and site by name.
void WriteUseLists(X3dScene& s, int depth) {
  const Skeleton& skeleton = s.body.skeleton();
  for (const Joint& j : skeleton.joints()) {
    s.out << Pad(depth) << "<HAnimJoint USE='" << DefName(s.options, j.name2) << "' containerField='joints'/>\n";
  }
  for (const Joint& j : skeleton.joints()) {
    s.out << Pad(depth) << "<HAnimSegment USE='" << DefName(s.options, j.segment2) << "' containerField='segments'/>\n";
  }
  for (const Site& site : skeleton.sites()) {
    s.out << Pad(depth) << "<HAnimSite USE='" << DefName(s.options, site.name2) << "' containerField='sites'/>\n";
  }
}

// The motion once more as an HAnimMotion (BVH-like channels, degrees). It is written disabled
// (motionsEnabled='false' on the humanoid) because the interpolators already drive the same
// joints and two animations of one joint fight; a viewer or tool can switch it on.
void WriteHAnimMotion(X3dScene& s, int depth) {
  const Motion& m = *s.motion;
  const Skeleton& skeleton = s.body.skeleton();
  std::string rotation_channels;
  for (char axis : kMotionOrder.Name()) rotation_channels += std::string(" ") + axis + "rotation";

  std::string joints, channels;
  for (const Joint& j : skeleton.joints()) {
    if (!joints.empty()) joints += ' ';
    joints += j.name2;
    if (!channels.empty()) channels += ' ';
    channels += j.parent < 0 ? "6 Xposition Yposition Zposition" : "3";
    channels += rotation_channels;
  }
  const scene::Animation a = scene::MakeAnimation(m);
  const double frame_duration = m.num_frames() >= 2 ? a.cycle_interval / (m.num_frames() - 1) : 1.0 / m.fps;

  s.out << Pad(depth) << "<HAnimMotion DEF='" << DefName(s.options, "Motion") << "' name='"
        << scene::SafeName(s.options.humanoid_name) << "_motion' loa='" << skeleton.loa() << "' joints='" << joints
        << "' channels='" << channels << "' frameDuration='" << Exact(frame_duration) << "' loop='"
        << (s.options.loop ? "true" : "false") << "' values='";
  for (int f = 0; f < m.num_frames(); ++f) {
    const Pose& p = m.frames[f];
    s.out << (f == 0 ? "" : "\n") << Exact(p.root_translation);
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      const Eigen::Vector3d degrees = ToEuler(p.rotations[j], kMotionOrder) * (180.0 / std::numbers::pi);
      s.out << " " << Exact(degrees);  // ten digits of degrees could lose 1e-9 rad
    }
  }
  s.out << "'/>\n";
}

void WriteHumanoid(X3dScene& s, int depth) {
  const Skeleton& skeleton = s.body.skeleton();
  const bool motion_node = s.options.hanim_motion && s.motion != nullptr && s.motion->num_frames() > 0;
  const std::string name = scene::SafeName(s.options.humanoid_name);
  s.out << Pad(depth) << "<HAnimHumanoid DEF='" << name << "' name='" << name
        << "' version='2.0' skeletalConfiguration='BASIC' loa='" << skeleton.loa() << "' info='"
        << util::EscapeXml(scene::MfString(scene::HumanoidInfo(s.body, s.options))) << "'"
        << (motion_node ? " motionsEnabled='false'" : "") << ">\n";
  WriteJoint(s, 0, depth + 1);
  WriteUseLists(s, depth + 1);
  if (motion_node) WriteHAnimMotion(s, depth + 1);
  s.out << Pad(depth) << "</HAnimHumanoid>\n";
}

void WriteRoute(X3dScene& s, const std::string& from, const char* from_field, const std::string& to,
                const char* to_field, int depth) {
  s.out << Pad(depth) << "<ROUTE fromNode='" << from << "' fromField='" << from_field << "' toNode='" << to
        << "' toField='" << to_field << "'/>\n";
}

// One TimeSensor driving an interpolator per moving joint (and the root translation).
void WriteInterpolators(X3dScene& s, int depth) {
  if (s.motion == nullptr) return;
  const scene::Animation a = scene::MakeAnimation(*s.motion);
  if (a.keys.empty()) return;
  const auto& joints = s.body.skeleton().joints();
  const std::string clock = DefName(s.options, "Clock");
  const std::string keys = scene::Keys(a);
  s.out << Pad(depth) << "<TimeSensor DEF='" << clock << "' cycleInterval='" << Exact(a.cycle_interval) << "' loop='"
        << (s.options.loop ? "true" : "false") << "'/>\n";
  for (int j : a.joints) {
    const std::string interpolator = DefName(s.options, joints[j].name2 + "_RotationInterpolator");
    s.out << Pad(depth) << "<OrientationInterpolator DEF='" << interpolator << "' key='" << keys << "' keyValue='"
          << scene::RotationKeyValues(*s.motion, j) << "'/>\n";
    WriteRoute(s, clock, "fraction_changed", interpolator, "set_fraction", depth);
    WriteRoute(s, interpolator, "value_changed", DefName(s.options, joints[j].name2), "set_rotation", depth);
  }
  if (a.root_translates) {
    const std::string interpolator = DefName(s.options, joints[0].name2 + "_TranslationInterpolator");
    s.out << Pad(depth) << "<PositionInterpolator DEF='" << interpolator << "' key='" << keys << "' keyValue='"
          << scene::TranslationKeyValues(*s.motion) << "'/>\n";
    WriteRoute(s, clock, "fraction_changed", interpolator, "set_fraction", depth);
    WriteRoute(s, interpolator, "value_changed", DefName(s.options, joints[0].name2), "set_translation", depth);
  }
}

}  // namespace

void WriteX3d(std::ostream& out, const Body& body, const Motion* motion, const SceneOptions& options) {
  scene::CheckSceneMotion(body, motion);
  X3dScene s{out, body, motion, options, scene::StillPose(body, motion), {}};
  const scene::View view = scene::FrontView(body);
  // HAnimMotion belongs to level 2 of the HAnim component; everything else to level 1.
  const bool motion_node = options.hanim_motion && motion != nullptr && motion->num_frames() > 0;

  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<X3D profile='Immersive' version='4.0' xmlns:xsd='http://www.w3.org/2001/XMLSchema-instance'"
      << " xsd:noNamespaceSchemaLocation='https://www.web3d.org/specifications/x3d-4.0.xsd'>\n"
      << "  <head>\n"
      << "    <component name='HAnim' level='" << (motion_node ? 2 : 1) << "'/>\n"
      << "    <meta name='title' content='" << util::EscapeXml(options.humanoid_name) << "'/>\n"
      << "    <meta name='generator' content='hanimcap'/>\n"
      << "  </head>\n"
      << "  <Scene>\n"
      << "    <NavigationInfo type='\"EXAMINE\" \"ANY\"'/>\n"
      << "    <Background skyColor='0.2 0.22 0.26'/>\n"
      << "    <DirectionalLight direction='-0.4 -0.6 -0.7' intensity='0.5'/>\n"
      << "    <Viewpoint description='Front' position='" << scene::Rounded(view.position) << "' centerOfRotation='"
      << scene::Rounded(view.center) << "' fieldOfView='" << scene::Rounded(view.field_of_view) << "'/>\n";
  WriteHumanoid(s, 2);
  WriteInterpolators(s, 2);
  out << "  </Scene>\n"
      << "</X3D>\n";
}

}  // namespace hanimcap::hanim
