#include "hanim/skeleton.h"

#include <stdexcept>

namespace hanimcap::hanim {

Skeleton Skeleton::Build(int loa, Table table) {
  if (loa < 0 || loa > 3) throw std::invalid_argument("H-Anim LOA must be 0, 1, 2 or 3, not " + std::to_string(loa));
  Skeleton s;
  s.loa_ = loa;
  s.table_ = table;

  std::unordered_map<std::string, Eigen::Vector3d> centers;
  for (const AnnexEntry& e : AnnexTable(loa, EntryKind::kJoint, table)) centers[e.name] = e.value;

  // Walk the LOA 3 tree; `present` maps every LOA 3 joint to the index of itself or of its
  // nearest present ancestor, which is where an absent joint's children and sites go.
  std::unordered_map<std::string, int> present;
  std::unordered_map<std::string, int> segment_owner;
  for (const JointInfo& info : JointTree()) {
    const int ancestor = info.parent.empty() ? -1 : present.at(info.parent);
    const auto c = centers.find(info.name);
    if (c == centers.end()) {
      present[info.name] = ancestor;
    } else {
      const int index = static_cast<int>(s.joints_.size());
      s.joints_.push_back({info.name, info.name2, info.segment, info.segment2, ancestor, c->second});
      present[info.name] = index;
    }
    segment_owner[info.segment] = present[info.name];
  }
  if (s.joints_.size() != centers.size()) throw std::logic_error("hanim: annex joint missing from the joint tree");

  for (const AnnexEntry& e : AnnexTable(loa, EntryKind::kSite, table)) {
    const SiteInfo* info = nullptr;
    for (const SiteInfo& si : SiteSegments()) {
      if (si.name == e.name) info = &si;
    }
    if (info == nullptr) throw std::logic_error("hanim: annex site " + e.name + " has no segment");
    s.sites_.push_back({e.name, info->name2, segment_owner.at(info->segment), e.value});
  }

  s.children_.resize(s.joints_.size());
  s.sites_of_.resize(s.joints_.size());
  for (int j = 0; j < s.num_joints(); ++j) {
    if (s.joints_[j].parent >= 0) s.children_[s.joints_[j].parent].push_back(j);
    s.joint_index_[s.joints_[j].name] = j;
    s.joint_index_[s.joints_[j].name2] = j;
  }
  for (int i = 0; i < static_cast<int>(s.sites_.size()); ++i) {
    s.sites_of_[s.sites_[i].joint].push_back(i);
    s.site_index_[s.sites_[i].name] = i;
    s.site_index_[s.sites_[i].name2] = i;
  }
  return s;
}

int Skeleton::JointIndex(std::string_view name) const {
  const auto it = joint_index_.find(std::string(name));
  return it == joint_index_.end() ? -1 : it->second;
}

std::vector<int> Skeleton::ChainTo(int joint) const {
  std::vector<int> chain;
  for (int j = joint; j >= 0; j = joints_[j].parent) chain.insert(chain.begin(), j);
  return chain;
}

int Skeleton::SiteIndex(std::string_view name) const {
  const auto it = site_index_.find(std::string(name));
  return it == site_index_.end() ? -1 : it->second;
}

}  // namespace hanimcap::hanim
