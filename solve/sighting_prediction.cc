#include "solve/sighting_prediction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "capture/tag_observation.h"
#include "util/option_check.h"

namespace hanimcap::solve {
namespace {

Eigen::Vector2d Centre(const std::array<Eigen::Vector2d, 4>& c) { return (c[0] + c[1] + c[2] + c[3]) / 4; }

}  // namespace

void SightingPredictionOptions::Check() const {
  util::CheckOption(util::IsPositiveFinite(held_sigma_px), "SightingPredictionOptions::held_sigma_px", held_sigma_px,
                    "must be positive and finite");
  util::CheckOption(util::IsPositiveFinite(free_sigma_px), "SightingPredictionOptions::free_sigma_px", free_sigma_px,
                    "must be positive and finite");
  util::CheckOption(util::IsPositiveFinite(max_tilt_deg) && max_tilt_deg < 90,
                    "SightingPredictionOptions::max_tilt_deg", max_tilt_deg, "must be positive and below 90");
  util::CheckOption(util::IsPositiveFinite(min_side_px), "SightingPredictionOptions::min_side_px", min_side_px,
                    "must be positive and finite");
  util::CheckOption(util::IsFiniteNotNegative(border_px), "SightingPredictionOptions::border_px", border_px,
                    "must be finite and not negative");
  util::CheckOption(rounds >= 0, "SightingPredictionOptions::rounds", rounds, "must not be negative (0: off)");
  util::CheckOption(max_skipped_frames >= 0, "SightingPredictionOptions::max_skipped_frames", max_skipped_frames,
                    "must not be negative (0: search every frame)");
  util::CheckOption(util::IsPositiveFinite(max_residual_chi2), "SightingPredictionOptions::max_residual_chi2",
                    max_residual_chi2, "must be positive and finite");
  util::CheckOption(util::IsPositiveFinite(max_moved_sigmas), "SightingPredictionOptions::max_moved_sigmas",
                    max_moved_sigmas, "must be positive and finite");
}

std::vector<std::array<Eigen::Vector3d, 4>> TagCornersAt(const hanim::Body& body,
                                                         const std::vector<hanim::PlacedTag>& tags,
                                                         const hanim::Pose& pose) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(body, pose, &world);
  std::vector<std::array<Eigen::Vector3d, 4>> out;
  out.reserve(tags.size());
  for (const hanim::PlacedTag& t : tags) out.push_back(hanim::TagCornersInWorld(t, world));
  return out;
}

bool ProjectTag(const calib::RigCamera& camera, const std::array<Eigen::Vector3d, 4>& world,
                std::array<Eigen::Vector2d, 4>* corners) {
  for (int k = 0; k < 4; ++k)
    if (!calib::ProjectWorldPoint(camera, world[k], &(*corners)[k]) || !(*corners)[k].allFinite()) return false;
  return true;
}

std::vector<PredictedSighting> PredictSightings(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags,
                                                const calib::Rig& rig, const InstantObservations& instant,
                                                const hanim::Pose& pose, const hanim::Pose* previous,
                                                const SightingPredictionOptions& options) {
  options.Check();
  const auto now = TagCornersAt(body, tags, pose);
  std::vector<std::array<Eigen::Vector3d, 4>> before;
  if (previous) before = TagCornersAt(body, tags, *previous);
  // Segments held by this instant's sightings (any camera's).
  std::vector<bool> held(body.num_joints(), false), sighted(rig.cameras.size() * tags.size(), false);
  for (const TagSighting& s : instant.sightings) {
    held[tags.at(s.tag).joint] = true;
    sighted.at(s.rig_camera * tags.size() + s.tag) = true;
  }
  const double min_facing = std::cos(options.max_tilt_deg * std::numbers::pi / 180);
  std::vector<PredictedSighting> out;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const calib::RigCamera& cam = rig.cameras[c];
    const Eigen::Vector3d eye = cam.T_world_cam.translation();
    for (size_t t = 0; t < tags.size(); ++t) {
      if (sighted[c * tags.size() + t]) continue;
      const auto& w = now[t];
      const Eigen::Vector3d centre = (w[0] + w[1] + w[2] + w[3]) / 4;
      const Eigen::Vector3d normal = (w[1] - w[0]).cross(w[3] - w[0]).normalized();
      if (normal.dot((eye - centre).normalized()) < min_facing) continue;
      PredictedSighting p;
      p.rig_camera = static_cast<int>(c);
      p.tag = static_cast<int>(t);
      if (!ProjectTag(cam, w, &p.corners) || capture::ShortestSidePx(p.corners) < options.min_side_px) continue;
      const bool inside = std::all_of(p.corners.begin(), p.corners.end(), [&](const Eigen::Vector2d& uv) {
        return uv.x() >= options.border_px && uv.y() >= options.border_px &&
               uv.x() <= cam.camera.width - 1 - options.border_px &&
               uv.y() <= cam.camera.height - 1 - options.border_px;
      });
      if (!inside) continue;
      p.sigma_px = options.held_sigma_px;
      if (!held[tags[t].joint]) {
        p.sigma_px = options.free_sigma_px;
        std::array<Eigen::Vector2d, 4> then;
        if (previous && ProjectTag(cam, before[t], &then)) p.sigma_px += (Centre(p.corners) - Centre(then)).norm();
      }
      out.push_back(p);
    }
  }
  return out;
}

double PredictionDistanceSigmas(const PredictedSighting& predicted, const TagSighting& found) {
  double sq = 0;
  for (int k = 0; k < 4; ++k) sq += (found.corners[k] - predicted.corners[k]).squaredNorm();
  return std::sqrt(sq / 4) / (std::numbers::sqrt2 * predicted.sigma_px);
}

double SightingResidualChi2(const hanim::Body& body, const std::vector<hanim::PlacedTag>& tags, const calib::Rig& rig,
                            const hanim::Pose& pose, const TagSighting& s, double min_sigma_px) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(body, pose, &world);
  std::array<Eigen::Vector2d, 4> at;
  if (!ProjectTag(rig.cameras.at(s.rig_camera), hanim::TagCornersInWorld(tags.at(s.tag), world), &at))
    return std::numeric_limits<double>::infinity();
  double chi2 = 0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Matrix2d cov = s.corner_cov[k] + min_sigma_px * min_sigma_px * Eigen::Matrix2d::Identity();
    const Eigen::Vector2d e = s.corners[k] - at[k];
    chi2 += e.dot(cov.inverse() * e);
  }
  return chi2;
}

}  // namespace hanimcap::solve
