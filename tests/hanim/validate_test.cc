// The validation routine finds each erratum of the raw annex, and nothing in the corrected table.
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "hanim/validate.h"

namespace hanimcap::hanim {
namespace {

using Kind = ValidationIssue::Kind;

// (kind, first name) -> magnitude
std::map<std::pair<Kind, std::string>, double> Found(Table table) {
  std::map<std::pair<Kind, std::string>, double> out;
  for (const ValidationIssue& i : ValidateTables(table)) out[{i.kind, i.names.front()}] = i.magnitude;
  return out;
}

TEST(Validate, CorrectedTablesAreClean) {
  for (const ValidationIssue& i : ValidateTables(Table::kCorrected)) ADD_FAILURE() << i.message;
}

TEST(Validate, OlecranonAndUlnarStyloidSignErrata) {
  const auto found = Found(Table::kAnnex);
  // Both lie on the wrong side by their full |x| and are far from their mirror twins.
  EXPECT_DOUBLE_EQ(found.at({Kind::kWrongSide, "l_olecranon"}), 0.1962);
  EXPECT_DOUBLE_EQ(found.at({Kind::kWrongSide, "l_ulnar_styloid"}), 0.2142);
  EXPECT_GT(found.at({Kind::kMirrorMismatch, "l_olecranon"}), 0.38);
  EXPECT_GT(found.at({Kind::kMirrorMismatch, "l_ulnar_styloid"}), 0.42);
}

TEST(Validate, WaistPreferredPostOffTheMidline) {
  EXPECT_DOUBLE_EQ(Found(Table::kAnnex).at({Kind::kWrongSide, "waist_preferred_post"}), 0.29);
}

TEST(Validate, RightPinkyDistalAbovePinky2) {
  const auto found = Found(Table::kAnnex);
  EXPECT_NEAR(found.at({Kind::kFingerOrder, "r_pinky3"}), 0.7540 - 0.7483, 1e-12);
  // The same erratum breaks the pinky3 pair's symmetry (and its tip's, measured from pinky3).
  EXPECT_GT(found.at({Kind::kMirrorMismatch, "l_pinky3"}), 0.02);
  EXPECT_GT(found.at({Kind::kMirrorMismatch, "l_pinky_distal_tip"}), 0.02);
}

TEST(Validate, RightToeTipUnderTheFloor) {
  const auto found = Found(Table::kAnnex);
  EXPECT_GT(found.at({Kind::kMirrorMismatch, "l_middistal_tip"}), 0.02);
  EXPECT_GT(found.at({Kind::kMirrorMismatch, "l_forefoot_tip"}), 0.02);
}

TEST(Validate, RawAnnexHasExactlyTheKnownErrata) {
  std::set<std::string> names;
  for (const auto& [key, magnitude] : Found(Table::kAnnex)) names.insert(key.second);
  EXPECT_EQ(names, (std::set<std::string>{"l_olecranon", "l_ulnar_styloid", "waist_preferred_post", "r_pinky3",
                                          "l_pinky3", "l_pinky_distal_tip", "l_middistal_tip", "l_forefoot_tip"}));
}

}  // namespace
}  // namespace hanimcap::hanim
