#include "hanim/markers.h"

#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "hanim/markers_yaml.h"
#include "util/text_file.h"

namespace hanimcap::hanim {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// The joint whose segment is called `segment` (1.1 or 2.0 name) at the skeleton's LOA, or the
// nearest present ancestor of the LOA 3 joint that owns it; -1 if no joint owns such a segment.
int SegmentJoint(const Skeleton& skeleton, const std::string& segment) {
  const JointInfo* owner = nullptr;
  for (const JointInfo& j : JointTree()) {
    if (j.segment == segment || j.segment2 == segment) owner = &j;
  }
  if (owner == nullptr) return -1;
  for (const JointInfo* j = owner; j != nullptr;) {
    const int index = skeleton.JointIndex(j->name);
    if (index >= 0) return index;
    const JointInfo* parent = nullptr;
    for (const JointInfo& p : JointTree()) {
      if (p.name == j->parent) parent = &p;
    }
    j = parent;
  }
  return -1;
}

// The tag's axes: z along the normal, y toward world up (or forward when the normal is nearly
// vertical) turned by `rotation` about z.
Eigen::Matrix3d TagAxes(const Eigen::Vector3d& normal, double rotation) {
  const Eigen::Vector3d z = normal.normalized();
  const Eigen::Vector3d up = std::abs(z.y()) > 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d y0 = (up - up.dot(z) * z).normalized();
  const Eigen::Vector3d x0 = y0.cross(z);
  Eigen::Matrix3d R;
  R.col(0) = std::cos(rotation) * x0 + std::sin(rotation) * y0;
  R.col(1) = -std::sin(rotation) * x0 + std::cos(rotation) * y0;
  R.col(2) = z;
  return R;
}

}  // namespace

int MarkerSet::Find(const std::string& family, int id) const {
  for (size_t i = 0; i < tags.size(); ++i) {
    if (tags[i].family == family && tags[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

std::array<Eigen::Vector3d, 4> TagCornersInTagFrame(double size) {
  const double h = size / 2;
  return {Eigen::Vector3d(-h, -h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(-h, h, 0)};
}

std::vector<PlacedTag> PlaceTags(const Body& body, const MarkerSet& markers) {
  const Skeleton& skeleton = body.skeleton();
  std::vector<PlacedTag> out;
  std::map<std::pair<std::string, int>, int> seen;
  for (const TagMount& t : markers.tags) {
    const std::string what = "marker " + t.family + " id " + std::to_string(t.id);
    if (!seen.emplace(std::make_pair(t.family, t.id), 0).second) throw std::invalid_argument(what + " is listed twice");
    const int site = skeleton.SiteIndex(t.site);
    if (site < 0) {
      throw std::invalid_argument(what + ": no site '" + t.site + "' at LOA " + std::to_string(skeleton.loa()));
    }
    const int joint = t.segment.empty() ? skeleton.sites()[site].joint : SegmentJoint(skeleton, t.segment);
    if (joint < 0) throw std::invalid_argument(what + ": no segment '" + t.segment + "'");
    if (!(t.size > 0) || !std::isfinite(t.size)) throw std::invalid_argument(what + ": size must be positive");
    if (!(t.normal.norm() > 1e-9) || !t.normal.allFinite())
      throw std::invalid_argument(what + ": normal must be a non-zero vector");
    if (!t.offset.allFinite() || !std::isfinite(t.rotation) || !std::isfinite(t.standoff)) {
      throw std::invalid_argument(what + ": offset, rotation and standoff must be finite");
    }
    // The offset is measured on the default body: it stretches with the carrying segment.
    const double scale = body.segment_scales()[joint];
    const Eigen::Vector3d centre = body.site(site) + scale * t.offset + t.standoff * t.normal.normalized();
    out.push_back({joint, Rigid{Eigen::Quaterniond(TagAxes(t.normal, t.rotation)), centre}, t.size});
  }
  return out;
}

TagMount MountForPlacement(const Body& body, const TagMount& nominal, const Rigid& T_rest_tag) {
  const Skeleton& skeleton = body.skeleton();
  const std::string what = "marker " + nominal.family + " id " + std::to_string(nominal.id);
  const int site = skeleton.SiteIndex(nominal.site);
  if (site < 0) {
    throw std::invalid_argument(what + ": no site '" + nominal.site + "' at LOA " + std::to_string(skeleton.loa()));
  }
  const int joint = nominal.segment.empty() ? skeleton.sites()[site].joint : SegmentJoint(skeleton, nominal.segment);
  if (joint < 0) throw std::invalid_argument(what + ": no segment '" + nominal.segment + "'");
  TagMount t = nominal;
  const Eigen::Matrix3d R = T_rest_tag.rotation.normalized().toRotationMatrix();
  t.normal = R.col(2);
  // TagAxes(normal, 0) gives the unturned x0, y0; the rotation is the angle of R's x in that plane.
  const Eigen::Matrix3d R0 = TagAxes(t.normal, 0);
  t.rotation = std::atan2(R.col(0).dot(R0.col(1)), R.col(0).dot(R0.col(0)));
  t.offset = (T_rest_tag.translation - body.site(site) - t.standoff * t.normal) / body.segment_scales()[joint];
  return t;
}

MarkerSet MarkerSetFromYaml(const YAML::Node& root, const util::YamlReader& r, const std::string& at) {
  if (!at.empty() && !root.IsMap())
    r.Fail(root, at, "expected a marker set (a map with format, version, tags), got " + util::Describe(root));
  if (at.empty()) r.ExpectFormat(root, "hanimcap-markers", 1);
  r.CheckKeys(root, at, {"format", "version", "name", "description", "tags"});
  MarkerSet m;
  if (const YAML::Node n = root["name"]) m.name = r.String(n, util::Field(at, "name"));
  if (const YAML::Node n = root["description"]) m.description = r.String(n, util::Field(at, "description"));
  const std::string tags_field = util::Field(at, "tags");
  const YAML::Node tags = r.List(r.Required(root, at, "tags", "a list of tags"), tags_field, "tag");
  for (size_t i = 0; i < tags.size(); ++i) {
    const YAML::Node n = tags[i];
    const std::string field = util::Index(tags_field, i);
    if (!n.IsMap())
      r.Fail(n, field, "expected a tag (a map with family, id, size, site, normal, ...), got " + util::Describe(n));
    r.CheckKeys(n, field, {"family", "id", "size", "site", "segment", "offset", "normal", "rotation_deg", "standoff"});
    TagMount t;
    if (const YAML::Node f = n["family"]) t.family = r.String(f, field + ".family");
    t.id = r.Integer(r.Required(n, field, "id", "the tag's id in its family"), field + ".id");
    if (t.id < 0) r.Fail(n["id"], field + ".id", "expected an id >= 0");
    t.size = r.Positive(r.Required(n, field, "size", "the black square's edge in metres"), field + ".size");
    t.site = r.String(r.Required(n, field, "site", "an H-Anim site name"), field + ".site");
    if (const YAML::Node f = n["segment"]) t.segment = r.String(f, field + ".segment");
    if (const YAML::Node f = n["offset"]) t.offset = r.Vector3(f, field + ".offset");
    t.normal = r.Vector3(r.Required(n, field, "normal", "[x, y, z], the outward skin normal"), field + ".normal");
    if (!(t.normal.norm() > 1e-9)) r.Fail(n["normal"], field + ".normal", "expected a non-zero vector");
    if (const YAML::Node f = n["rotation_deg"]) t.rotation = r.Number(f, field + ".rotation_deg") / kDegPerRad;
    if (const YAML::Node f = n["standoff"]) t.standoff = r.NonNegative(f, field + ".standoff");
    if (m.Find(t.family, t.id) >= 0) {
      r.Fail(n["id"], field + ".id", "tag " + t.family + " " + std::to_string(t.id) + " is listed twice");
    }
    m.tags.push_back(t);
  }
  return m;
}

MarkerSet ParseMarkerSet(const std::string& yaml, const std::string& source_name) {
  return MarkerSetFromYaml(util::LoadYaml(yaml, source_name), util::YamlReader(source_name), "");
}

MarkerSet ReadMarkerSet(const std::string& path) { return ParseMarkerSet(util::ReadTextFile(path), path); }

std::string MarkerSetToYaml(const MarkerSet& m) {
  using util::FormatNumber;
  using util::FormatVector;
  std::ostringstream out;
  out << "# hanimcap marker set: AprilTags stuck at H-Anim sites. Lengths in metres, humanoid rest\n"
         "# coordinates (+x the subject's left, +y up, +z front); see docs/MARKERS.md.\n";
  out << "format: hanimcap-markers\nversion: 1\n";
  out << "name: " << util::QuoteYaml(m.name) << "\n";
  if (!m.description.empty()) out << "description: " << util::QuoteYaml(m.description) << "\n";
  out << "tags:\n";
  for (const TagMount& t : m.tags) {
    out << "  - {family: " << t.family << ", id: " << t.id << ", size: " << FormatNumber(t.size)
        << ", site: " << t.site;
    if (!t.segment.empty()) out << ", segment: " << t.segment;
    if (t.offset != Eigen::Vector3d::Zero()) out << ", offset: " << FormatVector(t.offset);
    out << ", normal: " << FormatVector(t.normal);
    if (t.rotation != 0) out << ", rotation_deg: " << FormatNumber(t.rotation * kDegPerRad);
    out << ", standoff: " << FormatNumber(t.standoff) << "}\n";
  }
  return out.str();
}

void WriteMarkerSet(const MarkerSet& markers, const std::string& path) {
  util::WriteTextFileAtomically(path, MarkerSetToYaml(markers));
}

}  // namespace hanimcap::hanim
