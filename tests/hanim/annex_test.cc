// The compiled-in annex tables against the annex itself, and the skeletons derived from them.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "hanim/annex.h"
#include "hanim/body.h"
#include "hanim/skeleton.h"

namespace hanimcap::hanim {
namespace {

// The cells of a markdown table row "| a | b | c |" ({"a", "b", "c"}), or nothing for other lines.
std::vector<std::string> Cells(const std::string& line) {
  if (line.size() < 2 || line.front() != '|' || line.back() != '|') return {};
  std::vector<std::string> cells;
  size_t start = 1;
  for (size_t bar; (bar = line.find('|', start)) != std::string::npos; start = bar + 1) {
    std::string cell = line.substr(start, bar - start);
    cell.erase(0, cell.find_first_not_of(' '));
    cell.erase(cell.find_last_not_of(' ') + 1);
    cells.push_back(cell);
  }
  return cells;
}

const std::filesystem::path kAnnex = std::filesystem::path(HANIMCAP_SHARED_DIR) / "spec/hanim-1.1-annex.md";
const std::filesystem::path kSkeletonSpec = std::filesystem::path(HANIMCAP_SHARED_DIR) / "spec/hanim-skeleton.md";

TEST(Annex, MatchesTheSpecVerbatim) {
  if (!std::filesystem::exists(kAnnex)) GTEST_SKIP() << kAnnex << " not found";
  // Each "| Joint |" header opens the next LOA; "| Site |" switches to its site table.
  std::ifstream in(kAnnex);
  std::string line;
  int loa = -1;
  std::string kind;
  std::vector<std::string> spec;
  while (std::getline(in, line)) {
    if (line.rfind("| Joint |", 0) == 0) {
      ++loa;
      kind = "joint";
      continue;
    }
    if (line.rfind("| Site |", 0) == 0) {
      kind = "site";
      continue;
    }
    const auto cells = Cells(line);
    const bool row = cells.size() == 2 && std::count(cells[1].begin(), cells[1].end(), ' ') == 2;
    if (!kind.empty() && loa <= 3 && row) {
      spec.push_back(std::to_string(loa) + " " + kind + " " + cells[0] + " " + cells[1]);
    } else if (line.rfind("|---", 0) != 0 && !kind.empty() && line.rfind("LOA", 0) != 0) {
      kind.clear();
    }
  }
  std::vector<std::string> ours;
  for (const AnnexEntry& e : AnnexEntries()) {
    ours.push_back(std::to_string(e.loa) + " " + (e.kind == EntryKind::kJoint ? "joint" : "site") + " " + e.name + " " +
                   e.text);
  }
  EXPECT_EQ(ours, spec);
}

TEST(Skeleton, JointAndSiteCountsPerLoa) {
  const int joints[] = {1, 18, 71, 89};
  const int sites[] = {77, 81, 89, 89};
  for (int loa = 0; loa <= 3; ++loa) {
    for (Table t : {Table::kAnnex, Table::kCorrected}) {
      const Skeleton s = Skeleton::Build(loa, t);
      EXPECT_EQ(s.num_joints(), joints[loa]) << "LOA " << loa;
      EXPECT_EQ(static_cast<int>(s.sites().size()), sites[loa]) << "LOA " << loa;
    }
  }
  EXPECT_THROW(Skeleton::Build(4), std::invalid_argument);
  EXPECT_THROW(Skeleton::Build(-1), std::invalid_argument);
}

TEST(Skeleton, ParentsMatchTheSpecsLoaColumns) {
  if (!std::filesystem::exists(kSkeletonSpec)) GTEST_SKIP() << kSkeletonSpec << " not found";
  // | joint | parent (LOA 3) | first LOA | segment | 2.0 name | parent at LOA 2 | parent at LOA 1 |
  std::ifstream in(kSkeletonSpec);
  std::string line;
  const Skeleton s[] = {Skeleton::Build(0), Skeleton::Build(1), Skeleton::Build(2), Skeleton::Build(3)};
  int rows = 0;
  while (std::getline(in, line)) {
    // | joint | parent (LOA 3) | first LOA | segment | 2.0 name | parent at LOA 2 | parent at LOA 1 |
    const auto m = Cells(line);
    if (m.size() != 7 || m[2].size() != 1 || !std::isdigit(static_cast<unsigned char>(m[2][0]))) continue;
    ++rows;
    const std::string name = m[0];
    const std::string parent_at[] = {"", m[6], m[5], m[1]};
    for (int loa = 1; loa <= 3; ++loa) {
      const int j = s[loa].JointIndex(name);
      ASSERT_EQ(j >= 0, std::stoi(m[2]) <= loa) << name << " at LOA " << loa;
      if (j < 0) continue;
      const int p = s[loa].joints()[j].parent;
      EXPECT_EQ(p < 0 ? std::string("-") : s[loa].joints()[p].name, parent_at[loa]) << name << " at LOA " << loa;
      EXPECT_EQ(s[loa].joints()[j].name2, m[4]);
      EXPECT_EQ(s[loa].joints()[j].segment, m[3]);
    }
  }
  EXPECT_EQ(rows, 89);
}

TEST(Skeleton, ParentsComeBeforeChildren) {
  const Skeleton s = Skeleton::Build(3);
  for (int j = 0; j < s.num_joints(); ++j) EXPECT_LT(s.joints()[j].parent, j);
  EXPECT_EQ(s.joints()[0].name, "HumanoidRoot");
  EXPECT_EQ(s.joints()[0].name2, "humanoid_root");
}

TEST(Skeleton, SitesMoveToTheNearestPresentSegment) {
  const Skeleton loa1 = Skeleton::Build(1);
  const Skeleton loa3 = Skeleton::Build(3);
  const auto segment_of = [](const Skeleton& s, const char* site) {
    return s.joints()[s.sites()[s.SiteIndex(site)].joint].segment;
  };
  // l_forefoot is absent at LOA 1: its sites ride on l_middistal (l_midtarsal).
  EXPECT_EQ(segment_of(loa3, "l_metatarsal_pha5"), "l_forefoot");
  EXPECT_EQ(segment_of(loa1, "l_metatarsal_pha5"), "l_middistal");
  // The clavicle's sites go to l5 at LOA 1 (vl5 carries the whole torso there).
  EXPECT_EQ(segment_of(loa3, "l_acromion"), "l_clavicle");
  EXPECT_EQ(segment_of(loa1, "l_acromion"), "l5");
  EXPECT_EQ(segment_of(loa1, "l_hand_tip"), "l_hand");
  EXPECT_EQ(segment_of(loa1, "suprasternale"), "l5");
  EXPECT_EQ(segment_of(Skeleton::Build(2), "suprasternale"), "t1");
  const Skeleton loa0 = Skeleton::Build(0);
  for (const Site& site : loa0.sites()) EXPECT_EQ(loa0.joints()[site.joint].segment, "sacrum");
  // Both editions' names find the same entries.
  EXPECT_EQ(loa3.JointIndex("l_talocrural"), loa3.JointIndex("l_ankle"));
  EXPECT_EQ(loa3.SiteIndex("skull_vertex_tip"), loa3.SiteIndex("skull_tip"));
  EXPECT_EQ(loa3.JointIndex("no_such_joint"), -1);
}

// Identity-pose forward kinematics reproduces the tables: every joint centre and site of every
// LOA, raw annex values, to 1e-9 m.
TEST(Kinematics, IdentityPoseReproducesTheAnnex) {
  for (int loa = 0; loa <= 3; ++loa) {
    const Body body(Skeleton::Build(loa, Table::kAnnex));
    std::vector<Rigid> world;
    SegmentTransforms(body, Pose::Identity(body.num_joints()), &world);
    const auto joints = JointPositions(body, world);
    const auto sites = SitePositions(body, world);
    std::map<std::string, Eigen::Vector3d> got;
    for (int j = 0; j < body.num_joints(); ++j) got[body.skeleton().joints()[j].name] = joints[j];
    for (size_t s = 0; s < sites.size(); ++s) got[body.skeleton().sites()[s].name] = sites[s];
    int checked = 0;
    for (const AnnexEntry& e : AnnexEntries()) {
      if (e.loa != loa) continue;
      ASSERT_TRUE(got.count(e.name)) << e.name;
      EXPECT_LT((got[e.name] - e.value).norm(), 1e-9) << e.name << " at LOA " << loa;
      ++checked;
    }
    EXPECT_EQ(checked, static_cast<int>(got.size()));
  }
}

// The corrected table differs from the annex exactly at the errata, and nowhere else.
TEST(Errata, CorrectedTableDiffersExactlyAtTheErrata) {
  std::set<std::string> expected;
  for (const Erratum& e : Errata()) expected.insert(e.name);
  EXPECT_EQ(expected, (std::set<std::string>{"l_olecranon", "l_ulnar_styloid", "waist_preferred_post", "r_pinky3",
                                             "r_forefoot_tip", "r_middistal_tip"}));
  for (int loa = 0; loa <= 3; ++loa) {
    for (EntryKind kind : {EntryKind::kJoint, EntryKind::kSite}) {
      const auto raw = AnnexTable(loa, kind, Table::kAnnex);
      const auto fixed = AnnexTable(loa, kind, Table::kCorrected);
      ASSERT_EQ(raw.size(), fixed.size());
      for (size_t i = 0; i < raw.size(); ++i) {
        ASSERT_EQ(raw[i].name, fixed[i].name);
        const bool differs = raw[i].value != fixed[i].value;
        EXPECT_EQ(differs, expected.count(raw[i].name) > 0) << raw[i].name << " at LOA " << loa;
      }
    }
  }
  const auto value = [](const char* name, int loa, EntryKind kind, Table t) {
    for (const AnnexEntry& e : AnnexTable(loa, kind, t)) {
      if (e.name == name) return e.value;
    }
    return Eigen::Vector3d(Eigen::Vector3d::Constant(NAN));
  };
  EXPECT_EQ(value("l_olecranon", 1, EntryKind::kSite, Table::kCorrected), Eigen::Vector3d(0.1962, 1.1375, -0.1123));
  EXPECT_EQ(value("l_ulnar_styloid", 3, EntryKind::kSite, Table::kCorrected), Eigen::Vector3d(0.2142, 0.8529, -0.0648));
  EXPECT_EQ(value("waist_preferred_post", 0, EntryKind::kSite, Table::kCorrected),
            Eigen::Vector3d(0.0029, 1.0915, -0.1091));
  EXPECT_EQ(value("r_pinky3", 2, EntryKind::kJoint, Table::kCorrected), Eigen::Vector3d(-0.1908, 0.7308, -0.0960));
  EXPECT_EQ(value("r_forefoot_tip", 3, EntryKind::kSite, Table::kCorrected), Eigen::Vector3d(-0.1043, 0.0016, 0.1450));
  EXPECT_EQ(value("r_middistal_tip", 1, EntryKind::kSite, Table::kCorrected), Eigen::Vector3d(-0.1043, 0.0016, 0.1450));
  // The default skeleton is the corrected one.
  EXPECT_EQ(Skeleton::Build(1).table(), Table::kCorrected);
}

}  // namespace
}  // namespace hanimcap::hanim
