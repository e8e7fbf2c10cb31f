// The bundled recording walk3 (3 x 1280x720 MJPEG, 30 fps, a rendered walk with its truth) as the
// live solver's tests push it: its cameras and frames, its true rig and subject.
#pragma once

#include <string>
#include <vector>

#include "calib/rig.h"
#include "capture/frame.h"
#include "capture/session_reader.h"
#include "hanim/subject.h"

namespace hanimcap::test_util {

inline const std::string kWalk3 = std::string(HANIMCAP_SOURCE_DIR) + "/tests/recordings/walk3";

// The session's cameras and, per camera, its frames (undecoded: the live solver decodes) of the
// first `seconds`.
struct Walk3Frames {
  std::vector<capture::CameraInfo> cameras;
  std::vector<std::vector<capture::Frame>> frames;
};

inline Walk3Frames ReadWalk3(double seconds) {
  capture::SessionReaderOptions options;
  options.decode = false;
  capture::SessionReader reader(kWalk3, options);
  Walk3Frames r;
  r.cameras = reader.cameras();
  r.frames.resize(r.cameras.size());
  for (size_t c = 0; c < r.cameras.size(); ++c) {
    for (size_t k = 0; k < reader.num_frames(static_cast<int>(c)); ++k) {
      capture::Frame f = reader.ReadFrame(static_cast<int>(c), k, false);
      if (!r.frames[c].empty() && f.t_ns - r.frames[c].front().t_ns > static_cast<int64_t>(seconds * 1e9)) break;
      r.frames[c].push_back(std::move(f));
    }
  }
  return r;
}

inline hanim::Subject TruthSubject() {
  hanim::Subject s = hanim::ReadSubject(kWalk3 + "/truth/subject.yaml");
  s.loa = 1;
  return s;
}

inline calib::Rig TruthRig() { return calib::ReadRig(kWalk3 + "/truth/rig.yaml"); }

}  // namespace hanimcap::test_util
