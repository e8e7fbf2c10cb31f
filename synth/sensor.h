// The camera's sensor: radiance to 8-bit gray with black and white levels, Gaussian read noise and
// signal-dependent shot noise, rounding and clipping as a real ADC does.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/random.h"

namespace hanimcap::synth {

struct SensorOptions {
  double black_level = 10;   // DN read for no light
  double white_level = 225;  // DN read for radiance 1 (white paper facing the light)
  double read_noise = 1.5;   // Gaussian sigma in DN, the same in every pixel
  // DN per photo-electron: shot noise variance is gain * (signal - black level) in DN^2 (a webcam
  // at 0.05 DN/e- has a sigma of 3 DN at 200 DN). 0 turns shot noise off.
  double shot_noise_gain = 0.05;
};

// radiance (row-major) -> 8-bit gray. Draws from `rng` only when there is noise.
void Expose(const std::vector<float>& radiance, const SensorOptions& options, Rng& rng, std::vector<uint8_t>* gray);

}  // namespace hanimcap::synth
