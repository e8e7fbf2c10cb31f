#include "synth/tag_truth.h"

#include "calib/camera.h"
#include "hanim/markers.h"
#include "util/option_check.h"

namespace hanimcap::synth {
namespace {

bool InImage(const calib::RigCamera& camera, const RayMap& map, const Eigen::Vector3d& p_cam) {
  Eigen::Vector2d uv;
  if (!calib::ProjectPoint(camera.camera, p_cam, &uv) || !calib::IsInImage(camera.camera, uv)) return false;
  // Beyond the rays of the image, a distortion polynomial may fold a point back inside: the
  // renderer cannot see it there, so neither does the truth.
  if (camera.camera.model == calib::CameraModel::kPinholeRadtan &&
      p_cam.head<2>().norm() / p_cam.z() > map.max_radius * (1 + 1e-9)) {
    return false;
  }
  return true;
}

}  // namespace

void TruthOptions::Check() const {
  util::CheckOption(visibility_grid >= 1, "TruthOptions::visibility_grid", visibility_grid, "must be at least 1");
}

double TagVisibility(const CameraScene& scene, const calib::RigCamera& camera, const RayMap& map, int tag, int grid) {
  const TagView& v = scene.tags[tag];
  // The printed face must face the camera: the camera centre (the origin) on its +z side.
  if (!(v.ez.dot(v.origin) < 0)) return 0;
  const int num_solids = static_cast<int>(scene.solids.size());
  const int self = num_solids + tag;
  std::vector<int> candidates;
  int visible = 0;
  for (int i = 0; i < grid; ++i) {
    for (int k = 0; k < grid; ++k) {
      const double x = v.half_size * (2 * (i + 0.5) / grid - 1);
      const double y = v.half_size * (2 * (k + 0.5) / grid - 1);
      const Eigen::Vector3d p = v.origin + x * v.ex + y * v.ey;
      if (!(p.z() > 0) || !InImage(camera, map, p)) continue;
      const double nx = p.x() / p.z(), ny = p.y() / p.z();
      candidates.clear();
      for (int s = 0; s < num_solids; ++s) {
        const NormBox& b = scene.solids[s].box;
        if (nx >= b.x0 && nx <= b.x1 && ny >= b.y0 && ny <= b.y1) candidates.push_back(s);
      }
      for (int t = 0; t < static_cast<int>(scene.tags.size()); ++t) {
        const NormBox& b = scene.tags[t].box;
        if (t != tag && nx >= b.x0 && nx <= b.x1 && ny >= b.y0 && ny <= b.y1) candidates.push_back(num_solids + t);
      }
      for (int c = 0; c < static_cast<int>(scene.cards.size()); ++c) {
        const NormBox& b = scene.cards[c].box;
        if (nx >= b.x0 && nx <= b.x1 && ny >= b.y0 && ny <= b.y1) {
          candidates.push_back(num_solids + static_cast<int>(scene.tags.size()) + c);
        }
      }
      if (!Occluded(scene, p, candidates.data(), static_cast<int>(candidates.size()), self)) ++visible;
    }
  }
  return static_cast<double>(visible) / (grid * grid);
}

std::vector<TagTruth> ComputeTagTruth(const Figure& figure, const std::vector<hanim::Rigid>& world,
                                      const calib::RigCamera& camera, const RayMap& map, const CameraScene& scene,
                                      const TruthOptions& options) {
  std::vector<TagTruth> out;
  for (size_t i = 0; i < figure.tags.size(); ++i) {
    const std::array<Eigen::Vector3d, 4> corners = hanim::TagCornersInWorld(figure.tags[i], world);
    TagTruth t;
    t.tag = static_cast<int>(i);
    bool in_front = true;
    for (int k = 0; k < 4 && in_front; ++k) in_front = calib::ProjectWorldPoint(camera, corners[k], &t.corners[k]);
    if (!in_front) continue;
    t.visibility = TagVisibility(scene, camera, map, static_cast<int>(i), options.visibility_grid);
    out.push_back(t);
  }
  return out;
}

}  // namespace hanimcap::synth
