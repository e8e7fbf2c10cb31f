#include "synth/sensor.h"

#include <algorithm>
#include <cmath>

namespace hanimcap::synth {

void Expose(const std::vector<float>& radiance, const SensorOptions& o, Rng& rng, std::vector<uint8_t>* gray) {
  const size_t n = radiance.size();
  gray->resize(n);
  const float black = static_cast<float>(o.black_level);
  const float span = static_cast<float>(o.white_level - o.black_level);
  const auto quantise = [](float v) { return static_cast<uint8_t>(std::clamp(std::nearbyint(v), 0.0f, 255.0f)); };
  if (!(o.read_noise > 0) && !(o.shot_noise_gain > 0)) {
    for (size_t i = 0; i < n; ++i) (*gray)[i] = quantise(black + span * radiance[i]);
    return;
  }
  // Sigma by signal level, in quarter DN steps: a square root per pixel would cost more than the rest.
  constexpr int kSteps = 4;
  std::vector<float> sigma(256 * kSteps + 1);
  for (size_t k = 0; k < sigma.size(); ++k) {
    const double above_black = std::max(0.0, double(k) / kSteps - o.black_level);
    sigma[k] =
        static_cast<float>(std::sqrt(o.read_noise * o.read_noise + std::max(0.0, o.shot_noise_gain) * above_black));
  }
  const GaussianTable& gauss = StandardGaussianTable();
  float z[4];
  for (size_t i = 0; i < n; ++i) {
    if (i % 4 == 0) gauss.Draw4(rng, z);
    const float signal = black + span * radiance[i];
    const int k = static_cast<int>(std::clamp(signal, 0.0f, 256.0f) * kSteps);
    (*gray)[i] = quantise(signal + z[i % 4] * sigma[k]);
  }
}

}  // namespace hanimcap::synth
