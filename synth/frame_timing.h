// When each camera's frames are exposed and what timestamps they carry: every camera exposes at
// the same true instants (k / fps; a hardware-synchronised rig) or, free-running as webcams are,
// at its own phase within the frame interval, and stamps them with its own clock,
// which is off by a constant offset and jitters per frame; the host receives each frame a little
// later; some frames are dropped (a gap in the sequence numbers, as V4L2 shows it).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace hanimcap::synth {

struct TimingOptions {
  double clock_offset_max = 0.05;      // s: each camera's clock reads true time + U(-max, max)
  double jitter_sigma = 0.0003;        // s: Gaussian per frame on the device timestamp
  double host_latency = 0.025;         // s: from the middle of the exposure to the host receiving it...
  double host_latency_jitter = 0.002;  // s: ...plus |N(0, this)|
  double drop_probability = 0.002;     // per camera and frame
  // Free-running cameras (webcams are not triggered together): camera c > 0 exposes frame k at
  // k / fps + U(0, max); camera 0 at k / fps. 0: a hardware-synchronised rig.
  double exposure_phase_max = 0;                // s
  int64_t clock_start_ns = 10'000'000'000'000;  // the clocks' reading at true time 0 (CLOCK_MONOTONIC-like)
  // Which frames are recorded at all (empty: every frame). A frame it refuses is dropped by every
  // camera: its seq is skipped, as by a recorder that keeps only some frames (a calibration
  // recorder keeping the frames in which the board is held still).
  std::function<bool(int frame)> recorded;
};

struct FrameTiming {
  int64_t t_true_ns = 0;  // middle of the exposure, on the motion's time axis (frame k: k / fps + phase)
  int64_t t_ns = 0;       // the device timestamp written to the session
  int64_t host_t_ns = 0;  // the host timestamp written to the session
  bool dropped = false;
};

struct CameraTimeline {
  double clock_offset = 0;    // s
  double exposure_phase = 0;  // s, after camera 0's exposures
  std::vector<FrameTiming> frames;
};

// One timeline per camera, drawn from (seed, camera): the same for the same seed.
std::vector<CameraTimeline> PlanFrames(int cameras, int frames, double fps, const TimingOptions& options,
                                       uint64_t seed);

}  // namespace hanimcap::synth
