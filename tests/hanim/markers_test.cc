// Marker sets and subjects: the shipped set, tag placement, and their YAML files.
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "hanim/markers.h"
#include "hanim/subject.h"

namespace hanimcap::hanim {
namespace {

std::map<std::string, int> TagsPerSegment(const Body& body, const MarkerSet& m) {
  std::map<std::string, int> count;
  for (const PlacedTag& t : PlaceTags(body, m)) ++count[body.skeleton().joints()[t.joint].segment];
  return count;
}

TEST(DefaultMarkerSet, CoversEveryLoa1Segment) {
  const Body body(Skeleton::Build(1));
  const MarkerSet m = DefaultMarkerSet();
  const auto count = TagsPerSegment(body, m);
  for (const Joint& j : body.skeleton().joints()) {
    if (j.segment == "sacrum") {
      EXPECT_EQ(count.count("sacrum"), 0u);  // no extent of its own at LOA 1 (see default_markers.cc)
      continue;
    }
    const bool trunk_or_head = j.segment == "pelvis" || j.segment == "l5" || j.segment == "skull";
    EXPECT_GE(count.count(j.segment) ? count.at(j.segment) : 0, trunk_or_head ? 3 : 2) << j.segment;
  }
  std::set<int> ids;
  for (const TagMount& t : m.tags) {
    EXPECT_TRUE(ids.insert(t.id).second) << t.id;
    EXPECT_EQ(t.family, "tag36h11");
    EXPECT_GE(t.size, 0.04);
    EXPECT_LE(t.size, 0.06);
    EXPECT_NEAR(t.normal.norm(), 1.0, 1e-15);
  }
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), static_cast<int>(m.tags.size()) - 1);
  // The same set places on finer skeletons (tags ride on the segments of their sites there).
  EXPECT_NO_THROW(PlaceTags(Body(Skeleton::Build(3)), m));
}

TEST(DefaultMarkerSet, LeftAndRightAreMirrorImages) {
  // Every l_ limb tag has an r_ twin with the mirrored mount (x of offset and normal negated).
  const MarkerSet m = DefaultMarkerSet();
  int pairs = 0;
  for (const TagMount& l : m.tags) {
    if (l.site.rfind("l_", 0) != 0) continue;
    int twins = 0;
    for (const TagMount& r : m.tags) {
      twins += r.site == "r_" + l.site.substr(2) &&
               r.offset == Eigen::Vector3d(-l.offset.x(), l.offset.y(), l.offset.z()) &&
               r.normal == Eigen::Vector3d(-l.normal.x(), l.normal.y(), l.normal.z()) && r.size == l.size &&
               r.segment == (l.segment.empty() ? "" : "r_" + l.segment.substr(2));
    }
    EXPECT_EQ(twins, 1) << "tag " << l.id << " at " << l.site;
    ++pairs;
  }
  EXPECT_EQ(pairs, 19 + 5);  // the limb tags of one side, and the sided trunk and head tags
}

TEST(PlaceTags, FrameFollowsTheMount) {
  const Body body(Skeleton::Build(1));
  MarkerSet m;
  TagMount t;
  t.site = "navel";
  t.normal = {0, 0, 2};  // not unit: normalised
  t.standoff = 0.01;
  t.size = 0.06;
  m.tags.push_back(t);
  t.id = 1;
  t.site = "skull_tip";
  t.normal = {0, 1, 0};  // vertical: +y points forward
  t.rotation = M_PI / 2;
  m.tags.push_back(t);
  const auto placed = PlaceTags(body, m);
  const Skeleton& s = body.skeleton();
  EXPECT_EQ(s.joints()[placed[0].joint].segment, "l5");
  const Rigid& a = placed[0].T_rest_tag;
  EXPECT_LT((a.translation - (body.site(s.SiteIndex("navel")) + Eigen::Vector3d(0, 0, 0.01))).norm(), 1e-15);
  EXPECT_LT((a.rotation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LT((a.rotation * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  // Turned a quarter about the normal (right-hand rule): +y goes from forward (+z) to the left (+x).
  const Rigid& b = placed[1].T_rest_tag;
  EXPECT_LT((b.rotation * Eigen::Vector3d::UnitY() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  // Corners: counter-clockwise seen from the front, size apart.
  const auto c = TagCornersInTagFrame(0.06);
  EXPECT_NEAR((c[1] - c[0]).norm(), 0.06, 1e-15);
  EXPECT_GT((c[1] - c[0]).cross(c[2] - c[1]).z(), 0);
  std::vector<Rigid> world;
  SegmentTransforms(body, Pose::Identity(body.num_joints()), &world);
  const auto corners = TagCornersInWorld(placed[0], world);
  EXPECT_LT(((corners[0] + corners[2]) / 2 - a.translation).norm(), 1e-15);
}

TEST(PlaceTags, BadMountsAreNamed) {
  const Body body(Skeleton::Build(1));
  MarkerSet m;
  TagMount t;
  t.site = "no_such_site";
  m.tags = {t};
  try {
    PlaceTags(body, m);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no site 'no_such_site'"), std::string::npos) << e.what();
  }
  m.tags[0].site = "navel";
  m.tags[0].segment = "l_wing";
  EXPECT_THROW(PlaceTags(body, m), std::invalid_argument);
  m.tags[0].segment = "";
  m.tags.push_back(m.tags[0]);
  EXPECT_THROW(PlaceTags(body, m), std::invalid_argument);  // duplicate id
  // A segment absent at LOA 1 falls back to its nearest present ancestor.
  m.tags.resize(1);
  m.tags[0].site = "l_acromion";
  m.tags[0].segment = "l_clavicle";
  EXPECT_EQ(body.skeleton().joints()[PlaceTags(body, m)[0].joint].segment, "l5");
}

TEST(PlaceTags, OffsetsStretchWithTheSegment) {
  const Skeleton s = Skeleton::Build(1);
  std::vector<double> scales(s.num_joints(), 1.0);
  scales[s.JointIndex("l_shoulder")] = 1.2;
  MarkerSet m;
  TagMount t;
  t.site = "l_humeral_lateral_epicn";
  t.offset = {0, 0.1, 0};
  t.standoff = 0;
  m.tags = {t};
  const Body scaled(s, scales);
  const auto p = PlaceTags(scaled, m);
  EXPECT_LT((p[0].T_rest_tag.translation - (scaled.site(s.SiteIndex(t.site)) + Eigen::Vector3d(0, 0.12, 0))).norm(),
            1e-15);
}

TEST(MarkerSetYaml, RoundTrip) {
  MarkerSet m = DefaultMarkerSet();
  m.tags[3].rotation = 0.25;
  m.tags[4].family = "tagStandard41h12";
  const MarkerSet back = ParseMarkerSet(MarkerSetToYaml(m));
  ASSERT_EQ(back.tags.size(), m.tags.size());
  EXPECT_NEAR(back.tags[3].rotation, 0.25, 1e-15);  // written in degrees: may differ in the last bit
  MarkerSet m2 = back;
  m2.tags[3].rotation = m.tags[3].rotation;
  EXPECT_EQ(m2, m);
}

// `parse(yaml, source)` must throw a FormatError naming `field` on `line`.
template <typename Parse>
void ExpectErrorIn(Parse parse, const std::string& yaml, const std::string& field, int line) {
  try {
    parse(yaml, "m.yaml");
    ADD_FAILURE() << "no error for " << field;
  } catch (const FormatError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find("m.yaml:" + std::to_string(line) + ": "), std::string::npos) << e.what();
  }
}

void ExpectError(const std::string& yaml, const std::string& field, int line) {
  ExpectErrorIn(ParseMarkerSet, yaml, field, line);
}

TEST(MarkerSetYaml, ErrorsNameFieldAndLine) {
  const std::string head = "format: hanimcap-markers\nversion: 1\ntags:\n";
  ExpectError(head +
                  "  - {id: 0, size: 0.05, site: navel, normal: [0, 0, 1]}\n  - {id: 1, size: -1, site: navel, normal: "
                  "[0, 0, 1]}\n",
              "tags[1].size", 5);
  ExpectError(head + "  - {id: 0, size: 0.05, site: navel, normal: [0, 0]}\n", "tags[0].normal", 4);
  ExpectError(head + "  - {id: 0, size: 0.05, site: navel}\n", "tags[0].normal", 4);
  ExpectError(head + "  - {id: 0, size: 0.05, site: navel, normal: [0, 0, 1], colour: red}\n", "tags[0].colour", 4);
  ExpectError(head +
                  "  - {id: 0, size: 0.05, site: navel, normal: [0, 0, 1]}\n  - {id: 0, size: 0.05, site: navel, "
                  "normal: [1, 0, 0]}\n",
              "tags[1].id", 5);
  ExpectError("format: hanimcap-rig\nversion: 1\n", "format", 1);
  ExpectError(head + "  - {id: 0, size: 0.05, site: navel, normal: [0, 0, 0]}\n", "tags[0].normal", 4);
  ExpectError("format: hanimcap-markers\nversion: 1\ntags: [\n", "", 4);
}

TEST(SubjectYaml, RoundTripAndBody) {
  Subject s;
  s.name = "tall";
  s.segment_scales = {{"l_thigh", 1.07}, {"r_thigh", 1.05}, {"skull", 0.97}};
  s.markers = DefaultMarkerSet();
  s.markers.tags[2].offset.x() += 0.004;
  const Subject back = ParseSubject(SubjectToYaml(s));
  EXPECT_EQ(back, s);
  EXPECT_EQ(ParseSubject(SubjectToYaml(Subject{})), Subject{});  // no scales, no markers
  const Body body = MakeBody(back);
  EXPECT_EQ(body.segment_scales()[body.skeleton().JointIndex("l_hip")], 1.07);
  EXPECT_GT(body.Height(), Body(Skeleton::Build(1)).Height());
  s.segment_scales["l_wing"] = 1;
  EXPECT_THROW(MakeBody(s), std::invalid_argument);
  ExpectErrorIn(ParseSubject, "format: hanimcap-subject\nversion: 1\nsegment_scales:\n  l_thigh: 1.1\n  pelvis: 0\n",
                "segment_scales.pelvis", 5);
  ExpectErrorIn(ParseSubject,
                "format: hanimcap-subject\nversion: 1\nmarkers:\n  tags:\n    - {id: 0, size: 0.05, site: navel}\n",
                "markers.tags[0].normal", 5);
}

// Subject calibration writes its estimated placements as mounts: PlaceTags must give them back, on a
// scaled body, for tags turned and moved every way (normals near vertical included: the crown's).
TEST(MountForPlacement, PlaceTagsReproducesThePlacement) {
  Subject subject;
  subject.segment_scales = {{"l_forearm", 1.08}, {"skull", 0.93}, {"l_thigh", 1.05}, {"pelvis", 0.97}};
  const Body body = MakeBody(subject);
  const MarkerSet markers = DefaultMarkerSet();
  const std::vector<PlacedTag> placed = PlaceTags(body, markers);
  for (size_t t = 0; t < markers.tags.size(); ++t) {
    const double a = 0.7 * t;
    const Eigen::Vector3d axis = Eigen::Vector3d(std::cos(a), std::sin(2 * a), 0.5).normalized();
    const Rigid wanted{
        Eigen::Quaterniond(Eigen::AngleAxisd(0.05 + 0.1 * (t % 7), axis)) * placed[t].T_rest_tag.rotation,
        placed[t].T_rest_tag.translation + 0.01 * Eigen::Vector3d(std::sin(a), std::cos(a), -0.5)};
    const TagMount mount = MountForPlacement(body, markers.tags[t], wanted);
    EXPECT_EQ(mount.family, markers.tags[t].family);
    EXPECT_EQ(mount.id, markers.tags[t].id);
    EXPECT_EQ(mount.size, markers.tags[t].size);
    EXPECT_EQ(mount.site, markers.tags[t].site);
    EXPECT_EQ(mount.segment, markers.tags[t].segment);
    EXPECT_EQ(mount.standoff, markers.tags[t].standoff);
    MarkerSet one;
    one.tags = {mount};
    const PlacedTag back = PlaceTags(body, one).at(0);
    EXPECT_EQ(back.joint, placed[t].joint);
    EXPECT_LT((back.T_rest_tag.translation - wanted.translation).norm(), 1e-12) << t;
    EXPECT_LT((back.T_rest_tag.rotation.toRotationMatrix() - wanted.rotation.toRotationMatrix()).norm(), 1e-12) << t;
  }
  // The nominal placement gives back the nominal mount.
  const TagMount same = MountForPlacement(body, markers.tags[5], placed[5].T_rest_tag);
  EXPECT_LT((same.offset - markers.tags[5].offset).norm(), 1e-12);
  EXPECT_LT((same.normal - markers.tags[5].normal.normalized()).norm(), 1e-12);
  EXPECT_NEAR(same.rotation, markers.tags[5].rotation, 1e-12);
  TagMount unknown = markers.tags[0];
  unknown.site = "l_wingtip";
  EXPECT_THROW(MountForPlacement(body, unknown, placed[0].T_rest_tag), std::invalid_argument);
}

// The shipped hanim/markers/default-loa1.yaml is DefaultMarkerSet(); regenerate it with
// HANIMCAP_WRITE_MARKERS=1 after changing the set.
TEST(DefaultMarkerSet, ShippedFileMatches) {
  const std::string path = std::string(HANIMCAP_SOURCE_DIR) + "/hanim/markers/default-loa1.yaml";
  if (std::getenv("HANIMCAP_WRITE_MARKERS")) WriteMarkerSet(DefaultMarkerSet(), path);
  EXPECT_EQ(ReadMarkerSet(path), DefaultMarkerSet());
}

}  // namespace
}  // namespace hanimcap::hanim
