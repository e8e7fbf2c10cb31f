#include "hanim/validate.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>

#include "hanim/skeleton.h"

namespace hanimcap::hanim {
namespace {

std::string Mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", metres * 1000);
  return buf;
}

Eigen::Vector3d Mirror(const Eigen::Vector3d& v) { return {-v.x(), v.y(), v.z()}; }

bool IsLeft(const std::string& n) { return n.rfind("l_", 0) == 0; }
bool IsRight(const std::string& n) { return n.rfind("r_", 0) == 0; }
std::string Twin(const std::string& n) { return (IsLeft(n) ? "r_" : "l_") + n.substr(2); }

// Offset of an entry from its reference point in the skeleton (parent centre or segment joint).
Eigen::Vector3d LocalOffset(const Skeleton& s, const std::string& name, EntryKind kind) {
  if (kind == EntryKind::kJoint) {
    const Joint& j = s.joints()[s.JointIndex(name)];
    return j.parent < 0 ? j.center : Eigen::Vector3d(j.center - s.joints()[j.parent].center);
  }
  const Site& site = s.sites()[s.SiteIndex(name)];
  return site.translation - s.joints()[site.joint].center;
}

void CheckMirrors(Table table, const ValidationOptions& o, std::vector<ValidationIssue>* out) {
  // Report each pair once, at the lowest LOA that shows it, to keep the report readable.
  // Offsets are taken in the finest skeleton holding the entry: LOA 3, but LOA 1 for its own tips.
  const Skeleton loa3 = Skeleton::Build(3, table);
  const Skeleton loa1 = Skeleton::Build(1, table);
  std::set<std::string> reported;
  for (int loa = 1; loa <= 3; ++loa) {
    for (EntryKind kind : {EntryKind::kJoint, EntryKind::kSite}) {
      for (const AnnexEntry& e : AnnexTable(loa, kind, table)) {
        if (!IsLeft(e.name) || reported.count(e.name)) continue;
        const bool loa1_tip = kind == EntryKind::kSite && loa3.SiteIndex(e.name) < 0;
        const Skeleton& s = loa1_tip ? loa1 : loa3;
        const bool present =
            kind == EntryKind::kJoint ? s.JointIndex(Twin(e.name)) >= 0 : s.SiteIndex(Twin(e.name)) >= 0;
        if (!present) continue;
        const double d = (LocalOffset(s, e.name, kind) - Mirror(LocalOffset(s, Twin(e.name), kind))).norm();
        if (d <= o.mirror_tolerance) continue;
        reported.insert(e.name);
        out->push_back({ValidationIssue::Kind::kMirrorMismatch,
                        loa,
                        {e.name, Twin(e.name)},
                        d,
                        e.name + " and " + Twin(e.name) + " are not mirror images: their offsets differ by " + Mm(d)});
      }
    }
  }
}

void CheckSides(Table table, const ValidationOptions& o, std::vector<ValidationIssue>* out) {
  std::set<std::string> reported;
  for (int loa = 0; loa <= 3; ++loa) {
    for (EntryKind kind : {EntryKind::kJoint, EntryKind::kSite}) {
      for (const AnnexEntry& e : AnnexTable(loa, kind, table)) {
        if (reported.count(e.name)) continue;
        const double x = e.value.x();  // +x is the subject's left
        std::string why;
        double past = 0;
        if (IsLeft(e.name) && x < 0) {
          why = "a left-side entry lies on the right (x = " + e.text.substr(0, e.text.find(' ')) + ")";
          past = -x;
        } else if (IsRight(e.name) && x > 0) {
          why = "a right-side entry lies on the left";
          past = x;
        } else if (kind == EntryKind::kSite && !IsLeft(e.name) && !IsRight(e.name) &&
                   std::abs(x) > o.midline_tolerance) {
          why = "a midline site lies " + Mm(std::abs(x)) + " to the " + (x > 0 ? "left" : "right");
          past = std::abs(x);
        }
        if (why.empty()) continue;
        reported.insert(e.name);
        out->push_back({ValidationIssue::Kind::kWrongSide, loa, {e.name}, past, e.name + ": " + why});
      }
    }
  }
}

// "l_index2", "r_thumb1", ...: a joint of a finger chain (not the wrist).
bool IsFingerJoint(const std::string& name) {
  if (!(IsLeft(name) || IsRight(name)) || name.size() < 4 || !std::isdigit(static_cast<unsigned char>(name.back())))
    return false;
  const std::string finger = name.substr(2, name.size() - 3);
  return finger == "thumb" || finger == "index" || finger == "middle" || finger == "ring" || finger == "pinky";
}

void CheckFingers(Table table, std::vector<ValidationIssue>* out) {
  // Fingers hang down at rest, so each distal joint of a finger lies below its proximal one.
  const Skeleton s = Skeleton::Build(3, table);
  for (const Joint& j : s.joints()) {
    if (j.parent < 0) continue;
    const Joint& p = s.joints()[j.parent];
    const bool finger = IsFingerJoint(j.name) && IsFingerJoint(p.name);
    if (!finger || j.center.y() <= p.center.y()) continue;
    const double rise = j.center.y() - p.center.y();
    out->push_back({ValidationIssue::Kind::kFingerOrder,
                    2,
                    {j.name, p.name},
                    rise,
                    j.name + " is " + Mm(rise) + " above its proximal joint " + p.name});
  }
}

}  // namespace

const char* IssueKindName(ValidationIssue::Kind kind) {
  switch (kind) {
    case ValidationIssue::Kind::kMirrorMismatch:
      return "mirror";
    case ValidationIssue::Kind::kWrongSide:
      return "side";
    case ValidationIssue::Kind::kFingerOrder:
      return "finger";
  }
  return "?";
}

std::vector<ValidationIssue> ValidateTables(Table table, const ValidationOptions& options) {
  std::vector<ValidationIssue> out;
  CheckMirrors(table, options, &out);
  CheckSides(table, options, &out);
  CheckFingers(table, &out);
  return out;
}

}  // namespace hanimcap::hanim
