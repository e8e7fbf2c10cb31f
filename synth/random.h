// Seeded random numbers whose values are defined by this code alone (not by a standard library's
// distributions), so that one seed gives the same session on every build. Each random quantity of
// a render draws from its own stream, keyed by what it is for and by camera and frame, so that
// the order of the work (threads, cameras skipped) and new quantities added later change nothing
// else.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

namespace hanimcap::synth {

enum class Stream : uint64_t {
  kSubject = 1,  // body height and segment scales
  kMounts,       // tag mounting errors
  kBackground,   // the room's texture
  kTiming,       // clock offsets, timestamp jitter, dropped frames
  kNoise,        // sensor noise of one image
  kBoardMotion,  // a calibration board's poses
  kPhase,        // free-running cameras' exposure phases
};

// A 64-bit seed for (seed, stream, a, b), mixed by SplitMix64 so nearby inputs give unrelated seeds.
uint64_t StreamSeed(uint64_t seed, Stream stream, uint64_t a = 0, uint64_t b = 0);

using Rng = std::mt19937_64;  // its output sequence is fixed by the C++ standard
Rng MakeRng(uint64_t seed, Stream stream, uint64_t a = 0, uint64_t b = 0);

// Uniform in [0, 1) from the top 53 bits of one draw.
double Uniform01(Rng& rng);
double Uniform(Rng& rng, double lo, double hi);
// Gaussian by the Box-Muller transform (two draws per value; the second value is not kept, so
// every call consumes exactly two draws).
double Normal(Rng& rng, double mean, double sigma);
// Gaussian, redrawn until within `clip` sigmas of the mean (a body scale must stay plausible).
double ClippedNormal(Rng& rng, double mean, double sigma, double clip);

// Sensor noise needs a Gaussian per pixel, a million per image: Box-Muller would take longer than
// the rendering. This table holds the standard normal quantiles of 65536 equally likely bins
// (scaled to unit variance), so one 64-bit draw gives four Gaussian values by lookup. The largest
// value is 4.3 sigma; nothing beyond matters for 8-bit pixels.
class GaussianTable {
 public:
  GaussianTable();
  // Four standard normal values from one draw.
  void Draw4(Rng& rng, float out[4]) const {
    const uint64_t r = rng();
    out[0] = table_[r & 0xffff];
    out[1] = table_[(r >> 16) & 0xffff];
    out[2] = table_[(r >> 32) & 0xffff];
    out[3] = table_[r >> 48];
  }

 private:
  std::vector<float> table_;
};

const GaussianTable& StandardGaussianTable();

}  // namespace hanimcap::synth
