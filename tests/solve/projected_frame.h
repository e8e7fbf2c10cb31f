// What the initialisation and triangulation tests share: the default body wearing the default marker
// set in the studio4 rig, and one frame's sightings as exact projections plus Gaussian pixel noise.
// Cheaper than rendering (no detector in the loop), so the tests measure the geometry alone.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "calib/example_rigs.h"
#include "calib/rig.h"
#include "hanim/body.h"
#include "hanim/builtin_motions.h"
#include "hanim/markers.h"
#include "solve/instant_observations.h"
#include "synth/random.h"

namespace hanimcap::solve_test {

struct Scene {
  hanim::Body body{hanim::Skeleton::Build(1)};
  std::vector<hanim::PlacedTag> tags = hanim::PlaceTags(body, hanim::DefaultMarkerSet());
  calib::Rig rig = calib::ExampleRig("studio4");
};

inline hanim::Pose MotionPose(const hanim::Body& body, const std::string& motion, int frame) {
  return hanim::BuiltinMotion(motion, body.skeleton(), 4, 30).frames.at(frame);
}

struct ProjectOptions {
  // A tag is seen when its normal is within this of the line of sight to the camera...
  double max_view_angle_deg = 70;
  // ...its four corners land inside the image, every side this long (a tag36h11 square is 8
  // cells across: below 1 px per cell no detector decodes it)...
  double min_side_px = 8;
  // ...and keep(tag) holds (occlusion); empty: every tag.
  std::function<bool(int tag)> keep;
};

// Every tag seen (ProjectOptions) by each camera, its corners exact projections plus N(0, sigma)
// on each pixel coordinate, with that covariance. Occlusion by the body is not modelled. The noise
// is drawn from (seed, synth's subject stream), 8 draws per tag seen, in camera and tag order.
inline solve::InstantObservations Project(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                                          const calib::Rig& rig, const hanim::Pose& pose, double sigma_px,
                                          uint64_t seed, const ProjectOptions& options = {}) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(body, pose, &world);
  synth::Rng rng = synth::MakeRng(seed, synth::Stream::kSubject);
  solve::InstantObservations frame;
  const double min_cos = std::cos(options.max_view_angle_deg * 3.14159265358979323846 / 180);
  for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
    const calib::RigCamera& cam = rig.cameras[c];
    for (int t = 0; t < static_cast<int>(tags.size()); ++t) {
      if (options.keep && !options.keep(t)) continue;
      const hanim::Rigid T_world_tag = world[tags[t].joint] * tags[t].T_rest_tag;
      const Eigen::Vector3d normal = T_world_tag.rotation * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d to_camera = (cam.T_world_cam.translation() - T_world_tag.translation).normalized();
      if (!(normal.dot(to_camera) > min_cos)) continue;
      const auto corners = hanim::TagCornersInWorld(tags[t], world);
      solve::TagSighting s;
      s.rig_camera = c;
      s.tag = t;
      bool seen = true;
      for (int k = 0; k < 4 && seen; ++k) {
        seen = calib::ProjectWorldPoint(cam, corners[k], &s.corners[k]) && calib::IsInImage(cam.camera, s.corners[k]);
      }
      for (int k = 0; k < 4 && seen; ++k) seen = (s.corners[k] - s.corners[(k + 1) % 4]).norm() >= options.min_side_px;
      if (!seen) continue;
      for (int k = 0; k < 4; ++k) {
        s.corners[k] += Eigen::Vector2d(synth::Normal(rng, 0, sigma_px), synth::Normal(rng, 0, sigma_px));
        s.corner_cov[k] = Eigen::Matrix2d::Identity() * sigma_px * sigma_px;
      }
      frame.sightings.push_back(s);
    }
  }
  return frame;
}

inline solve::InstantObservations Project(const Scene& scene, const hanim::Pose& pose, double sigma_px, uint64_t seed,
                                          const ProjectOptions& options = {}) {
  return Project(scene.body, scene.tags, scene.rig, pose, sigma_px, seed, options);
}

}  // namespace hanimcap::solve_test
