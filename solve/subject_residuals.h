// The residuals of subject calibration's joint problem (solve/subject_problem.h): a tag's rest
// placement as a function of the segment scales and its mount correction, one sighting's whitened
// reprojection error through it, and the priors on a scale, a mount correction and a time offset.
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/rig.h"
#include "hanim/pose.h"
#include "hanim/skeleton.h"

namespace hanimcap::solve {

// One tag's rest placement as a function of the segment scales and its mount correction: PlaceTags'
// rule (site + scale * offset + standoff * normal, axes TagAxes(normal, rotation)) on hanim::Body's
// scaling (a segment's scale moves its children's centres and its sites away from its joint's
// centre), from the unscaled skeleton. Body's vertical shift is left out: it moves every rest point
// alike, which the root translation absorbs; the calibration moves the poses and the result by it.
// The correction turns the tag about its own centre (rotation vector), then moves it, in rest
// coordinates.
struct TagModel {
  const hanim::Skeleton* skeleton = nullptr;
  int joint = 0;                                       // the segment that carries the tag
  std::vector<int> site_chain;                         // root .. the joint of the segment that holds the site
  Eigen::Vector3d site = Eigen::Vector3d::Zero();      // unscaled rest position
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();    // the mount's offset: stretches with `joint`'s scale
  Eigen::Vector3d standoff = Eigen::Vector3d::Zero();  // standoff * unit normal
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // nominal tag axes in rest coordinates

  // The joints whose scales move the tag.
  std::vector<int> ScaledJoints() const {
    std::vector<int> out = skeleton->ChainTo(joint);
    out.insert(out.end(), site_chain.begin(), site_chain.end());
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // The tag centre at rest (before the mount correction's translation). `scale(j)`: joint j's scale.
  template <typename T, typename Scale>
  hanim::Vec3<T> Centre(const Scale& scale) const {
    const auto& joints = skeleton->joints();
    hanim::Vec3<T> c = joints[site_chain[0]].center.template cast<T>();
    for (size_t i = 1; i < site_chain.size(); ++i) {
      c += scale(site_chain[i - 1]) *
           (joints[site_chain[i]].center - joints[site_chain[i - 1]].center).template cast<T>();
    }
    const int s = site_chain.back();
    return c + scale(s) * (site - joints[s].center).template cast<T>() + scale(joint) * offset.template cast<T>() +
           standoff.template cast<T>();
  }
};

// One sighting in the joint problem: 8 residuals, the 4 corners' whitened reprojection errors. Its
// parameter blocks, in order: the frame's root translation (3); the quaternion (Eigen's order) of each
// joint from the root to the tag's segment (4 each); the scale of each of `scaled` (1 each); the
// tag's mount correction (6: rotation vector, translation); with a time offset, its camera's (1), by
// which each corner moves along its (fixed) velocity.
struct SubjectSightingResidual {
  TagModel tag;
  std::vector<int> chain;
  std::vector<int> scaled;
  std::array<Eigen::Vector3d, 4> corners;  // in the tag frame
  const calib::Camera* camera = nullptr;
  Eigen::Matrix3d R_cam_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cam_world = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector2d, 4> observed;
  std::array<Eigen::Matrix2d, 4> whitening;
  bool timed = false;
  std::array<Eigen::Vector3d, 4> velocity;  // world, m/s

  template <typename T>
  bool Project(T const* const* p, T uv[4][2]) const {
    const size_t first_scale = 1 + chain.size();
    const auto scale = [&](int joint) -> T {
      return p[first_scale + (std::lower_bound(scaled.begin(), scaled.end(), joint) - scaled.begin())][0];
    };
    const T* mount = p[first_scale + scaled.size()];
    const hanim::Vec3<T> centre = tag.Centre<T>(scale) + hanim::Vec3<T>(mount[3], mount[4], mount[5]);

    // hanim::SegmentTransforms' recursion along the chain, on the scaled centres.
    const auto& joints = tag.skeleton->joints();
    hanim::RigidT<T> world{Eigen::Quaternion<T>::Identity(), Eigen::Map<const hanim::Vec3<T>>(p[0])};
    hanim::Vec3<T> c = joints[chain[0]].center.template cast<T>();
    for (size_t i = 0; i < chain.size(); ++i) {
      if (i > 0) c += scale(chain[i - 1]) * (joints[chain[i]].center - joints[chain[i - 1]].center).template cast<T>();
      const Eigen::Quaternion<T> q(Eigen::Map<const Eigen::Quaternion<T>>(p[1 + i]));
      world = world * hanim::RigidT<T>{q, c - q * c};
    }

    T intrinsics[4], distortion[5];
    for (int i = 0; i < 4; ++i) intrinsics[i] = T(camera->intrinsics[i]);
    for (int i = 0; i < 5; ++i) distortion[i] = T(camera->distortion[i]);
    const Eigen::Matrix<T, 3, 3> R_cw = R_cam_world.template cast<T>();
    const hanim::Vec3<T> t_cw = t_cam_world.template cast<T>();
    for (int k = 0; k < 4; ++k) {
      const hanim::Vec3<T> a = (tag.axes * corners[k]).template cast<T>();
      hanim::Vec3<T> turned;
      ceres::AngleAxisRotatePoint(mount, a.data(), turned.data());
      hanim::Vec3<T> world_point = world * (centre + turned);
      if (timed) world_point += p[first_scale + scaled.size() + 1][0] * velocity[k].template cast<T>();
      const hanim::Vec3<T> pc = R_cw * world_point + t_cw;
      if (!calib::ProjectPoint(camera->model, intrinsics, distortion, pc.data(), uv[k])) return false;
    }
    return true;
  }

  template <typename T>
  bool operator()(T const* const* p, T* residuals) const {
    T uv[4][2];
    if (!Project(p, uv)) return false;
    for (int k = 0; k < 4; ++k) {
      const T ex = uv[k][0] - T(observed[k].x()), ey = uv[k][1] - T(observed[k].y());
      residuals[2 * k] = T(whitening[k](0, 0)) * ex + T(whitening[k](0, 1)) * ey;
      residuals[2 * k + 1] = T(whitening[k](1, 0)) * ex + T(whitening[k](1, 1)) * ey;
    }
    return true;
  }

  // Sum of squared pixel errors over the 4 corners; false behind the camera.
  bool SquaredError(const std::vector<double*>& blocks, double* sum_sq) const {
    double uv[4][2];
    if (!Project(blocks.data(), uv)) return false;
    *sum_sq = 0;
    for (int k = 0; k < 4; ++k) *sum_sq += (Eigen::Vector2d(uv[k][0], uv[k][1]) - observed[k]).squaredNorm();
    return true;
  }
};

// A sighting has 20-40 parameters; derivatives 4 at a time are the fastest (short Jets stay in
// registers).
using SubjectSightingCost = ceres::DynamicAutoDiffCostFunction<SubjectSightingResidual, 4>;

// A scalar's prior: (x - centre) / sigma.
struct ScalarPriorCost {
  double centre = 0;
  double sigma = 0;

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    residual[0] = (x[0] - T(centre)) / T(sigma);
    return true;
  }
};

// The mount correction's prior toward none: the rotation's angle and the translation, in sigmas.
struct MountPriorCost {
  double rotation_sigma = 0;
  double position_sigma = 0;

  template <typename T>
  bool operator()(const T* mount, T* residuals) const {
    for (int i = 0; i < 3; ++i) residuals[i] = mount[i] / T(rotation_sigma);
    for (int i = 3; i < 6; ++i) residuals[i] = mount[i] / T(position_sigma);
    return true;
  }
};

}  // namespace hanimcap::solve
