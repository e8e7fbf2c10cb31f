// The H-Anim 1.1 annex tables and the skeleton structure, as compiled-in data (hanim/data/*.tsv).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace hanimcap::hanim {

// Which variant of the annex values to use. The raw annex has a few errata (hanim/data/errata.tsv);
// rendering and solving use the corrected variant unless told otherwise.
enum class Table { kAnnex, kCorrected };

const char* TableName(Table table);  // "annex" | "corrected"
bool ParseTable(const std::string& name, Table* table);

enum class EntryKind { kJoint, kSite };

// One row of an annex table: a joint centre or a site translation at one LOA, in metres.
struct AnnexEntry {
  int loa = 0;
  EntryKind kind = EntryKind::kJoint;
  std::string name;
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  std::string text;  // the three numbers exactly as printed in the annex
};

// All rows of the eight annex tables (joints and sites of LOA 0..3), in the annex order.
const std::vector<AnnexEntry>& AnnexEntries();

// The rows of one LOA's joint or site table, with the errata applied for Table::kCorrected.
std::vector<AnnexEntry> AnnexTable(int loa, EntryKind kind, Table table);

struct Erratum {
  EntryKind kind = EntryKind::kSite;
  std::string name;
  int axis = 0;  // 0 = x, 1 = y, 2 = z
  double annex_value = 0;
  double corrected_value = 0;
  std::string reason;
};

const std::vector<Erratum>& Errata();

// One joint of the LOA 3 tree, parents before children.
struct JointInfo {
  std::string name;      // H-Anim 1.1 name
  std::string parent;    // LOA 3 parent, empty for the root
  int first_loa = 0;     // lowest LOA whose table has this joint
  std::string segment;   // H-Anim 1.1 name of the segment the joint moves
  std::string name2;     // HAnim 2.0 joint name
  std::string segment2;  // HAnim 2.0 segment name
};

const std::vector<JointInfo>& JointTree();

// A site and the LOA 3 segment it belongs to (LOA 1's tips name LOA 1 segments).
struct SiteInfo {
  std::string name;
  std::string segment;
  std::string name2;  // HAnim 2.0 site name
};

const std::vector<SiteInfo>& SiteSegments();

}  // namespace hanimcap::hanim
