#include "synth/studio.h"

#include <stdexcept>
#include <utility>

#include "hanim/body.h"

namespace hanimcap::synth {
namespace {

std::vector<hanim::Rigid> Transforms(const Figure& figure, const hanim::Pose& pose) {
  std::vector<hanim::Rigid> world;
  hanim::SegmentTransforms(figure.body, pose, &world);
  return world;
}

}  // namespace

void StudioOptions::Check() const {
  raster.Check();
  truth.Check();
}

RoomViews MakeRoomViews(const calib::Rig& rig, uint64_t seed, const StudioOptions& options) {
  options.Check();
  RoomViews v{MakeRoom(options.room, rig, seed, options.lighting), {}, {}};
  for (const calib::RigCamera& c : rig.cameras) {
    if (c.camera.width <= 0 || c.camera.height <= 0) {
      throw std::invalid_argument("camera " + c.camera.name + " has no image size");
    }
    v.rays.push_back(MakeRayMap(c.camera));
    v.backgrounds.push_back(RenderRoom(v.rays.back(), c, v.room, options.raster));
  }
  return v;
}

std::vector<float> RenderScenes(const RayMap& rays, const std::vector<float>& background,
                                const std::vector<CameraScene>& scenes, const RasterOptions& options) {
  if (scenes.empty()) throw std::invalid_argument("no scene to render");
  std::vector<float> image, sum;
  for (const CameraScene& scene : scenes) {
    RenderScene(rays, background, scene, options, &image);
    if (scenes.size() == 1) return image;
    if (sum.empty()) sum.assign(image.size(), 0.0f);
    for (size_t i = 0; i < image.size(); ++i) sum[i] += image[i];
  }
  const float scale = 1.0f / static_cast<float>(scenes.size());
  for (float& v : sum) v *= scale;
  return sum;
}

Studio MakeStudio(const calib::Rig& rig, const hanim::Subject& subject, uint64_t seed, const StudioOptions& options) {
  options.Check();
  if (rig.cameras.empty()) throw std::invalid_argument("the rig has no cameras");
  Figure figure = MakeFigure(subject, options.print, options.surface);
  RoomViews views = MakeRoomViews(rig, seed, options);
  return Studio{rig,     std::move(figure),     std::move(views.room),
                options, std::move(views.rays), std::move(views.backgrounds)};
}

std::vector<float> RenderRadiance(const Studio& studio, int camera, const std::vector<hanim::Pose>& poses) {
  if (poses.empty()) throw std::invalid_argument("no pose to render");
  const calib::RigCamera& cam = studio.rig.cameras.at(camera);
  std::vector<CameraScene> scenes;
  for (const hanim::Pose& pose : poses) {
    scenes.push_back(MakeCameraScene(studio.figure, Transforms(studio.figure, pose), cam, studio.options.lighting,
                                     studio.options.materials));
  }
  return RenderScenes(studio.rays.at(camera), studio.backgrounds.at(camera), scenes, studio.options.raster);
}

std::vector<TagTruth> TruthAt(const Studio& studio, int camera, const hanim::Pose& pose) {
  const calib::RigCamera& cam = studio.rig.cameras.at(camera);
  const std::vector<hanim::Rigid> world = Transforms(studio.figure, pose);
  const CameraScene scene =
      MakeCameraScene(studio.figure, world, cam, studio.options.lighting, studio.options.materials);
  return ComputeTagTruth(studio.figure, world, cam, studio.rays[camera], scene, studio.options.truth);
}

}  // namespace hanimcap::synth
