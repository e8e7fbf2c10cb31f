#include "pipeline/board_session.h"

#include <algorithm>

namespace hanimcap::pipeline {

synth::BoardMotion PlanBoardSession(const calib::Board& board, const calib::Rig& rig,
                                    const BoardSessionSettings& settings) {
  synth::BoardMotionOptions o;
  o.views_per_camera = settings.views_per_camera;
  o.views_per_pair = settings.views_per_pair;
  o.seed = settings.seed;
  o.hold_seconds = std::max(o.hold_seconds, 1 / settings.fps);
  o.floor_seconds = std::max(o.floor_seconds, 1 / settings.fps);
  return synth::PlanBoardMotion(board, rig, o);
}

synth::SessionRenderOptions BoardSessionRenderOptions(const BoardSessionSettings& settings,
                                                      const synth::BoardMotion& motion, const std::string& created_by) {
  synth::SessionRenderOptions o;
  o.seed = settings.seed;
  o.fps = settings.fps;
  o.format = settings.raw ? capture::PixelFormat::kGray8 : capture::PixelFormat::kMjpeg;
  o.jpeg_quality = settings.jpeg_quality;
  o.exposure = std::min(o.exposure, 1 / settings.fps);
  o.sensor.read_noise = settings.noise;
  o.created_by = created_by;
  if (settings.held_only) o.timing.recorded = synth::HeldFramesOnly(motion, settings.fps);
  return o;
}

}  // namespace hanimcap::pipeline
