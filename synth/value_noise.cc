#include "synth/value_noise.h"

#include <cmath>

namespace hanimcap::synth {
namespace {

// A lattice point's value in [0, 1): a hash of its coordinates and the seed.
double LatticeValue(uint64_t seed, int64_t ix, int64_t iy) {
  uint64_t h =
      seed ^ (static_cast<uint64_t>(ix) * 0x9e3779b97f4a7c15ull) ^ (static_cast<uint64_t>(iy) * 0xc2b2ae3d27d4eb4full);
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
  h ^= h >> 31;
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

double Quintic(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

}  // namespace

double ValueNoise(uint64_t seed, double x, double y) {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx);
  const int64_t iy = static_cast<int64_t>(fy);
  const double tx = Quintic(x - fx);
  const double ty = Quintic(y - fy);
  const double v00 = LatticeValue(seed, ix, iy);
  const double v10 = LatticeValue(seed, ix + 1, iy);
  const double v01 = LatticeValue(seed, ix, iy + 1);
  const double v11 = LatticeValue(seed, ix + 1, iy + 1);
  const double a = v00 + (v10 - v00) * tx;
  const double b = v01 + (v11 - v01) * tx;
  return a + (b - a) * ty;
}

double FractalNoise(uint64_t seed, double x, double y, const FractalNoiseOptions& options) {
  double sum = 0;
  double weight = 0;
  double amplitude = 1;
  double frequency = 1 / options.period;
  for (int o = 0; o < options.octaves; ++o) {
    // Each octave its own lattice (seed + o), shifted so that lattice lines do not line up.
    sum += amplitude *
           ValueNoise(seed + 0x632be59bd9b4e019ull * (o + 1), x * frequency + 0.37 * o, y * frequency + 0.71 * o);
    weight += amplitude;
    amplitude *= options.persistence;
    frequency *= 2;
  }
  return weight > 0 ? sum / weight : 0.5;
}

}  // namespace hanimcap::synth
