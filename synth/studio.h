// What stays fixed while a session renders: the figure (subject, tags, surface), the room, and
// per camera its ray map and its view of the empty room. Rendering a frame then only traces the
// figure.
#pragma once

#include <cstdint>
#include <vector>

#include "calib/rig.h"
#include "hanim/pose.h"
#include "hanim/subject.h"
#include "synth/body_surface.h"
#include "synth/figure.h"
#include "synth/raster.h"
#include "synth/ray_map.h"
#include "synth/room.h"
#include "synth/scene.h"
#include "synth/tag_pattern.h"
#include "synth/tag_truth.h"

namespace hanimcap::synth {

struct StudioOptions {
  Lighting lighting;
  TagMaterials materials;
  TagPrintOptions print;
  BodySurfaceOptions surface;
  RoomOptions room;
  RasterOptions raster;
  TruthOptions truth;

  // Throws std::invalid_argument naming the field for what raster's and truth's Check() refuse.
  void Check() const;
};

struct Studio {
  calib::Rig rig;
  Figure figure;
  Room room;
  StudioOptions options;
  std::vector<RayMap> rays;                     // per camera
  std::vector<std::vector<float>> backgrounds;  // per camera: the empty room's radiance
};

// What a studio holds whatever is filmed in it: the room, and per camera its rays and its view of
// the empty room (the tagged figure's studio and the calibration board's share it).
struct RoomViews {
  Room room;
  std::vector<RayMap> rays;
  std::vector<std::vector<float>> backgrounds;
};

// `seed` draws the room's texture. Throws std::invalid_argument for options that fail Check() or a
// camera without an image size.
RoomViews MakeRoomViews(const calib::Rig& rig, uint64_t seed, const StudioOptions& options = {});

// A camera's radiance image of `scenes` in front of its room, averaged: one scene is an instant,
// several are the sub-frames of a motion-blurred exposure.
std::vector<float> RenderScenes(const RayMap& rays, const std::vector<float>& background,
                                const std::vector<CameraScene>& scenes, const RasterOptions& options);

// `seed` draws the room's texture. Throws std::invalid_argument for options that fail Check(), a rig
// without cameras or a subject that cannot be built.
Studio MakeStudio(const calib::Rig& rig, const hanim::Subject& subject, uint64_t seed,
                  const StudioOptions& options = {});

// Camera `camera`'s radiance image (width * height, row-major) averaged over `poses`: one pose is
// an instant, several are the sub-frames of a motion-blurred exposure.
std::vector<float> RenderRadiance(const Studio& studio, int camera, const std::vector<hanim::Pose>& poses);

// The truth of every tag in front of camera `camera` at `pose`.
std::vector<TagTruth> TruthAt(const Studio& studio, int camera, const hanim::Pose& pose);

}  // namespace hanimcap::synth
