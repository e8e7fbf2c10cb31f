// A body: a skeleton with per-segment scale factors (one subject's proportions), and forward
// kinematics over it.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "hanim/pose.h"
#include "hanim/skeleton.h"

namespace hanimcap::hanim {

class Body {
 public:
  // `segment_scales` has one factor per joint (the segment it moves) or is empty for all 1.
  // Scaling segment j by s moves each child joint's centre and each of the segment's sites away
  // from joint j's centre by the factor s; everything further down moves with them. The body is
  // then shifted vertically so that its lowest point at rest stays at the default body's height,
  // so a scaled subject still stands on the floor. Throws std::invalid_argument on a wrong count
  // or a factor that is not positive and finite.
  explicit Body(Skeleton skeleton, std::vector<double> segment_scales = {});

  const Skeleton& skeleton() const { return skeleton_; }
  const std::vector<double>& segment_scales() const { return scales_; }
  int num_joints() const { return skeleton_.num_joints(); }

  // Rest positions (humanoid coordinates) after scaling.
  const Eigen::Vector3d& center(int joint) const { return centers_[joint]; }
  const Eigen::Vector3d& site(int site) const { return sites_[site]; }
  const std::vector<Eigen::Vector3d>& centers() const { return centers_; }
  const std::vector<Eigen::Vector3d>& sites() const { return sites_; }

  // Standing height at rest: the top of the head (skull_tip) above the lowest point of the body.
  double Height() const;
  // Length of the segment moved by `joint`: the largest distance from its centre to a child's
  // centre, or to one of its sites for a segment without children.
  double SegmentLength(int joint) const;

 private:
  Skeleton skeleton_;
  std::vector<double> scales_;
  std::vector<Eigen::Vector3d> centers_;
  std::vector<Eigen::Vector3d> sites_;
};

// Forward kinematics. `world[j]` maps humanoid rest coordinates of segment j (its geometry, its
// sites, its joint centre) to the world: world[j] = world[parent] * T_j * C_j * R_j * C_j^-1,
// with T only at the root.
template <typename T>
void SegmentTransforms(const Body& body, const PoseT<T>& pose, std::vector<RigidT<T>>* world) {
  const int n = body.num_joints();
  world->resize(n);
  const auto& joints = body.skeleton().joints();
  for (int j = 0; j < n; ++j) {
    const Vec3<T> c = body.center(j).template cast<T>();
    RigidT<T> local{pose.rotations[j], c - pose.rotations[j] * c};
    if (joints[j].parent < 0) {
      local.translation += pose.root_translation;
      (*world)[j] = local;
    } else {
      (*world)[j] = (*world)[joints[j].parent] * local;
    }
  }
}

// World positions of every joint centre and every site for a pose.
template <typename T>
std::vector<Vec3<T>> JointPositions(const Body& body, const std::vector<RigidT<T>>& world) {
  std::vector<Vec3<T>> out(body.num_joints());
  for (int j = 0; j < body.num_joints(); ++j) out[j] = world[j] * body.center(j).template cast<T>();
  return out;
}

template <typename T>
std::vector<Vec3<T>> SitePositions(const Body& body, const std::vector<RigidT<T>>& world) {
  const auto& sites = body.skeleton().sites();
  std::vector<Vec3<T>> out(sites.size());
  for (size_t s = 0; s < sites.size(); ++s) out[s] = world[sites[s].joint] * body.site(s).template cast<T>();
  return out;
}

}  // namespace hanimcap::hanim
