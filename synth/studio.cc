#include "synth/studio.h"

#include <stdexcept>

#include "hanim/body.h"

namespace synth {
namespace {

std::vector<hanim::Rigid> Transforms(const Figure& figure, const hanim::Pose& pose) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(figure.body, pose, &world);
  return world;
}

}  // namespace

Studio MakeStudio(const calib::Rig& rig, const hanim::Subject& subject, uint64_t seed, const StudioOptions& options) {
  if (rig.cameras.empty()) throw std::invalid_argument("the rig has no cameras");
  Studio s{rig, MakeFigure(subject, options.print, options.surface), MakeRoom(options.room, rig, seed, options.lighting),
           options, {}, {}};
  for (const calib::RigCamera& c : rig.cameras) {
    if (c.camera.width <= 0 || c.camera.height <= 0) {
      throw std::invalid_argument("camera " + c.camera.name + " has no image size");
    }
    s.rays.push_back(MakeRayMap(c.camera));
    s.backgrounds.push_back(RenderRoom(s.rays.back(), c, s.room, options.raster));
  }
  return s;
}

std::vector<float> RenderRadiance(const Studio& studio, int camera, const std::vector<hanim::Pose>& poses) {
  if (poses.empty()) throw std::invalid_argument("no pose to render");
  const calib::RigCamera& cam = studio.rig.cameras.at(camera);
  std::vector<float> image, sum;
  for (const hanim::Pose& pose : poses) {
    const CameraScene scene =
        MakeCameraScene(studio.figure, Transforms(studio.figure, pose), cam, studio.options.lighting, studio.options.materials);
    RenderScene(studio.rays[camera], studio.backgrounds[camera], scene, studio.options.raster, &image);
    if (poses.size() == 1) return image;
    if (sum.empty()) sum.assign(image.size(), 0.0f);
    for (size_t i = 0; i < image.size(); ++i) sum[i] += image[i];
  }
  const float scale = 1.0f / static_cast<float>(poses.size());
  for (float& v : sum) v *= scale;
  return sum;
}

std::vector<TagTruth> TruthAt(const Studio& studio, int camera, const hanim::Pose& pose) {
  const calib::RigCamera& cam = studio.rig.cameras.at(camera);
  const std::vector<hanim::Rigid> world = Transforms(studio.figure, pose);
  const CameraScene scene = MakeCameraScene(studio.figure, world, cam, studio.options.lighting, studio.options.materials);
  return ComputeTagTruth(studio.figure, world, cam, studio.rays[camera], scene, studio.options.truth);
}

}  // namespace synth
