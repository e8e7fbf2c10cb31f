// Seeded value noise on the plane: random values on an integer lattice, blended smoothly between
// lattice points, summed over octaves of halving period (fractal noise). The room's walls and
// floor get their texture from it, so the background has detail at every scale, as a real room has.
#pragma once

#include <cstdint>

namespace hanimcap::synth {

// In [0, 1]; continuous, with a continuous gradient (quintic blending).
double ValueNoise(uint64_t seed, double x, double y);

struct FractalNoiseOptions {
  double period = 1.0;  // of the coarsest octave, in the units of x and y
  int octaves = 5;
  double persistence = 0.5;  // amplitude ratio of successive octaves
};

// In [0, 1], mean about 0.5: the octaves' weighted average.
double FractalNoise(uint64_t seed, double x, double y, const FractalNoiseOptions& options);

}  // namespace hanimcap::synth
