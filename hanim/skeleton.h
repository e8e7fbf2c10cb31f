// An H-Anim 1.1 skeleton at one level of articulation, assembled from the annex tables by the rules
// of the spec: a joint is present at LOA n if the LOA n table lists it; its parent is its nearest
// present LOA 3 ancestor; a site whose segment's joint is absent moves to that ancestor's segment.
#pragma once

#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "hanim/annex.h"

namespace hanimcap::hanim {

// Which edition's names a file uses: H-Anim 1.1 (VRML97, X3D 3.x) or HAnim 2.0 (X3D 4.0).
enum class Naming { kHAnim11, kHAnim20 };

struct Joint {
  std::string name;      // H-Anim 1.1
  std::string name2;     // HAnim 2.0
  std::string segment;   // the segment this joint moves, H-Anim 1.1 name
  std::string segment2;  // HAnim 2.0 segment name
  int parent = -1;       // index into Skeleton::joints(), always smaller than this joint's; -1 for the root
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // humanoid coordinates at rest, metres

  const std::string& Name(Naming n) const { return n == Naming::kHAnim11 ? name : name2; }
  const std::string& SegmentName(Naming n) const { return n == Naming::kHAnim11 ? segment : segment2; }
};

struct Site {
  std::string name;
  std::string name2;
  int joint = 0;                                          // the joint whose segment carries the site
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // humanoid coordinates at rest, metres

  const std::string& Name(Naming n) const { return n == Naming::kHAnim11 ? name : name2; }
};

class Skeleton {
 public:
  // Throws std::invalid_argument for an LOA outside 0..3.
  static Skeleton Build(int loa, Table table = Table::kCorrected);

  int loa() const { return loa_; }
  Table table() const { return table_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Site>& sites() const { return sites_; }
  int num_joints() const { return static_cast<int>(joints_.size()); }

  // Index of the joint or site with this H-Anim 1.1 or HAnim 2.0 name, or -1.
  int JointIndex(std::string_view name) const;
  int SiteIndex(std::string_view name) const;

  const std::vector<int>& Children(int joint) const { return children_[joint]; }
  // The joints from the root down to `joint`, both included: those whose rotation moves its segment.
  std::vector<int> ChainTo(int joint) const;
  const std::vector<int>& SitesOf(int joint) const { return sites_of_[joint]; }

 private:
  Skeleton() = default;

  int loa_ = 0;
  Table table_ = Table::kCorrected;
  std::vector<Joint> joints_;
  std::vector<Site> sites_;
  std::vector<std::vector<int>> children_;
  std::vector<std::vector<int>> sites_of_;
  std::unordered_map<std::string, int> joint_index_;
  std::unordered_map<std::string, int> site_index_;
};

}  // namespace hanimcap::hanim
