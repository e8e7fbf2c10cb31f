#include "synth/frame_timing.h"

#include <cmath>

#include "synth/random.h"

namespace hanimcap::synth {

std::vector<CameraTimeline> PlanFrames(int cameras, int frames, double fps, const TimingOptions& o, uint64_t seed) {
  std::vector<CameraTimeline> out(cameras);
  for (int c = 0; c < cameras; ++c) {
    Rng rng = MakeRng(seed, Stream::kTiming, static_cast<uint64_t>(c));
    CameraTimeline& line = out[c];
    line.clock_offset = Uniform(rng, -o.clock_offset_max, o.clock_offset_max);
    // A stream of its own, so that synchronised renders stay as they were.
    if (c > 0 && o.exposure_phase_max > 0) {
      Rng phase = MakeRng(seed, Stream::kPhase, static_cast<uint64_t>(c));
      line.exposure_phase = Uniform(phase, 0, o.exposure_phase_max);
    }
    for (int k = 0; k < frames; ++k) {
      FrameTiming f;
      f.t_true_ns = std::llround((k / fps + line.exposure_phase) * 1e9);
      // Three draws per frame whatever the options, so that changing one leaves the others alone.
      const double jitter = Normal(rng, 0, o.jitter_sigma);
      const double latency = o.host_latency + std::abs(Normal(rng, 0, o.host_latency_jitter));
      f.dropped = Uniform01(rng) < o.drop_probability || (o.recorded && !o.recorded(k));
      f.t_ns = o.clock_start_ns + f.t_true_ns + std::llround((line.clock_offset + jitter) * 1e9);
      f.host_t_ns = o.clock_start_ns + f.t_true_ns + std::llround(latency * 1e9);
      line.frames.push_back(f);
    }
  }
  return out;
}

}  // namespace hanimcap::synth
