#include "hanim/body.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace hanimcap::hanim {
namespace {

double LowestPoint(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double low = std::numeric_limits<double>::infinity();
  for (const auto& p : a) low = std::min(low, p.y());
  for (const auto& p : b) low = std::min(low, p.y());
  return low;
}

}  // namespace

Body::Body(Skeleton skeleton, std::vector<double> segment_scales)
    : skeleton_(std::move(skeleton)), scales_(std::move(segment_scales)) {
  const int n = skeleton_.num_joints();
  if (scales_.empty()) scales_.assign(n, 1.0);
  if (static_cast<int>(scales_.size()) != n) {
    throw std::invalid_argument("body: " + std::to_string(scales_.size()) + " segment scales for a skeleton of " +
                                std::to_string(n) + " joints");
  }
  for (int j = 0; j < n; ++j) {
    if (!(scales_[j] > 0) || !std::isfinite(scales_[j])) {
      throw std::invalid_argument("body: scale of segment " + skeleton_.joints()[j].segment + " must be positive");
    }
  }
  const auto& joints = skeleton_.joints();
  centers_.resize(n);
  // Written as rest value + displacement so that unit scales reproduce the annex values bit for
  // bit (centre_p + (c_j - c_p) would round).
  for (int j = 0; j < n; ++j) {
    const int p = joints[j].parent;
    centers_[j] = joints[j].center;
    if (p >= 0)
      centers_[j] += (centers_[p] - joints[p].center) + (scales_[p] - 1) * (joints[j].center - joints[p].center);
  }
  const auto& sites = skeleton_.sites();
  sites_.resize(sites.size());
  for (size_t s = 0; s < sites.size(); ++s) {
    const int j = sites[s].joint;
    sites_[s] = sites[s].translation + (centers_[j] - joints[j].center) +
                (scales_[j] - 1) * (sites[s].translation - joints[j].center);
  }

  std::vector<Eigen::Vector3d> rest_centers, rest_sites;
  for (const Joint& j : joints) rest_centers.push_back(j.center);
  for (const Site& s : sites) rest_sites.push_back(s.translation);
  const Eigen::Vector3d shift(0, LowestPoint(rest_centers, rest_sites) - LowestPoint(centers_, sites_), 0);
  for (auto& c : centers_) c += shift;
  for (auto& s : sites_) s += shift;
}

double Body::Height() const {
  const int top = skeleton_.SiteIndex("skull_tip");
  if (top < 0) throw std::logic_error("body: the skeleton has no skull_tip site");
  return sites_[top].y() - LowestPoint(centers_, sites_);
}

double Body::SegmentLength(int joint) const {
  double length = 0;
  for (int c : skeleton_.Children(joint)) length = std::max(length, (centers_[c] - centers_[joint]).norm());
  if (skeleton_.Children(joint).empty()) {
    for (int s : skeleton_.SitesOf(joint)) length = std::max(length, (sites_[s] - centers_[joint]).norm());
  }
  return length;
}

}  // namespace hanimcap::hanim
