// The settings of a rendered calibration session, as `hanimcap render-board` takes them and
// `hanimcap bench calib` renders its sessions with: one place, so that a benchmark's session is the
// one a user renders with the same options.
#pragma once

#include <cstdint>
#include <string>

#include "calib/board.h"
#include "calib/rig.h"
#include "synth/board_motion.h"
#include "synth/session_render.h"

namespace hanimcap::pipeline {

struct BoardSessionSettings {
  int views_per_camera = synth::BoardMotionOptions{}.views_per_camera;
  int views_per_pair = synth::BoardMotionOptions{}.views_per_pair;
  uint64_t seed = 1;  // board poses, room, noise, timing
  double fps = 30;
  double noise = synth::SensorOptions{}.read_noise;  // DN
  int jpeg_quality = 90;
  bool raw = false;        // GREY frames instead of MJPEG
  bool held_only = false;  // one frame per held pose (synth::HeldFramesOnly)
};

// The board's motion through the rig's views. At a low frame rate every held pose, the floor's too,
// is held for a frame period at least, so that it lands in a frame. Throws as PlanBoardMotion.
synth::BoardMotion PlanBoardSession(const calib::Board& board, const calib::Rig& rig,
                                    const BoardSessionSettings& settings);

// The render options for that motion (no progress callback).
synth::SessionRenderOptions BoardSessionRenderOptions(const BoardSessionSettings& settings,
                                                      const synth::BoardMotion& motion, const std::string& created_by);

}  // namespace hanimcap::pipeline
