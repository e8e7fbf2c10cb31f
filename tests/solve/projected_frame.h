// What the initialisation and triangulation tests share: the default body wearing the default marker
// set in the studio4 rig, and one frame's sightings as exact projections plus Gaussian pixel noise.
// Cheaper than rendering (no detector in the loop), so the tests measure the geometry alone.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "calib/example_rigs.h"
#include "calib/rig.h"
#include "hanim/body.h"
#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "solve/frame_observations.h"

namespace solve_test {

struct Scene {
  hanim::Body body{hanim::Skeleton::Build(1)};
  std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, hanim::DefaultMarkerSet());
  calib::Rig rig = calib::ExampleRig("studio4");
};

inline hanim::Pose MotionPose(const hanim::Body& body, const std::string& motion, int frame) {
  return hanim::BuiltinMotion(motion, body.skeleton(), 4, 30).frames.at(frame);
}

// Every tag whose face turns toward a camera (its normal within `max_view_angle_deg` of the line of
// sight) with all four corners inside that camera's image and every side at least `min_side_px`
// long (a tag36h11 square is 8 cells across: below 1 px per cell no detector decodes it). Occlusion by the body is not modelled.
inline solve::FrameObservations Project(const Scene& scene, const hanim::Pose& pose, double sigma_px, uint64_t seed,
                                        double max_view_angle_deg = 70, double min_side_px = 8) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(scene.body, pose, &world);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma_px);
  solve::FrameObservations frame;
  const double min_cos = std::cos(max_view_angle_deg * 3.14159265358979323846 / 180);
  for (int c = 0; c < static_cast<int>(scene.rig.cameras.size()); ++c) {
    const calib::RigCamera& cam = scene.rig.cameras[c];
    for (int t = 0; t < static_cast<int>(scene.tags.size()); ++t) {
      const hanim::Rigid T_world_tag = world[scene.tags[t].joint] * scene.tags[t].T_rest_tag;
      const Eigen::Vector3d normal = T_world_tag.rotation * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d to_camera = (cam.T_world_cam.translation() - T_world_tag.translation).normalized();
      if (normal.dot(to_camera) < min_cos) continue;
      const auto corners = hanim::TagCornersInWorld(scene.tags[t], world);
      solve::TagSighting s;
      s.camera = c;
      s.tag = t;
      bool inside = true;
      for (int k = 0; k < 4 && inside; ++k) {
        inside = calib::ProjectWorldPoint(cam, corners[k], &s.corners[k]) && calib::IsInImage(cam.camera, s.corners[k]);
        s.corners[k] += Eigen::Vector2d(noise(rng), noise(rng));
        s.corner_cov[k] = Eigen::Matrix2d::Identity() * sigma_px * sigma_px;
      }
      for (int k = 0; k < 4 && inside; ++k) inside = (s.corners[k] - s.corners[(k + 1) % 4]).norm() >= min_side_px;
      if (inside) frame.sightings.push_back(s);
    }
  }
  return frame;
}

}  // namespace solve_test
