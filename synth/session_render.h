// A whole synthetic session: the figure moving through a motion, seen by every camera of a rig,
// written as a capture session (session.json, one frame file per camera) with its ground truth in
// truth/ (docs/SYNTH.md describes the files).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "calib/rig.h"
#include "capture/frame_source.h"
#include "hanim/markers.h"
#include "hanim/motion.h"
#include "hanim/subject.h"
#include "synth/frame_timing.h"
#include "synth/sensor.h"
#include "synth/studio.h"

namespace hanimcap::synth {

struct SessionRenderOptions {
  uint64_t seed = 1;  // room texture, sensor noise, timing; the subject is drawn by the caller
  double fps = 30;    // frames per second of every camera
  int frames = 0;     // how many frames each camera records
  capture::PixelFormat format = capture::PixelFormat::kMjpeg;
  int jpeg_quality = 90;
  int blur_samples = 1;    // sub-frame renders averaged over the exposure; 1: no motion blur
  double exposure = 0.01;  // s, the time the exposure spans (what motion blur integrates)
  SensorOptions sensor;
  TimingOptions timing;
  StudioOptions studio;
  std::string created_by = "hanimcap render";
  // Called after every frame (all cameras) with the frames done and the total.
  std::function<void(int done, int total)> progress;

  // Throws std::invalid_argument naming the field for settings that cannot be rendered: fps not
  // positive, frames or blur_samples below 1, an exposure outside 0 .. one frame period, a JPEG
  // quality outside 1-100 (MJPEG), and what studio's Check() refuses.
  void Check() const;
};

struct SessionRenderSummary {
  int frames = 0;
  int cameras = 0;
  int images_written = 0;
  int images_dropped = 0;
  double render_seconds = 0;  // tracing, sensor and encoding, without the one-off setup
  double ms_per_image = 0;    // render_seconds / images rendered
};

// Renders `motion` (from its first frame on) as worn by `subject` into a new session folder
// `folder`. `nominal` is the marker set as specified (stored as the session's markers.yaml; the
// subject carries the tags as mounted). Throws capture::SessionError if the folder holds a session
// already or cannot be written, std::invalid_argument for options that fail Check() and inputs that
// do not fit together (the motion's LOA and the subject's, an unknown tag family).
SessionRenderSummary RenderSession(const std::string& folder, const hanim::Motion& motion, const calib::Rig& rig,
                                   const hanim::MarkerSet& nominal, const hanim::Subject& subject,
                                   const SessionRenderOptions& options);

}  // namespace hanimcap::synth
