#include "synth/random.h"

#include <cmath>
#include <numbers>

namespace hanimcap::synth {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// The standard normal quantile: Acklam's rational approximation (relative error 1.2e-9), then one
// Halley step on erfc, which brings it to double precision.
double NormalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double plow = 0.02425;
  double x;
  if (p < plow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - plow) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::numbers::sqrt2) - p;
  const double u = e * std::sqrt(2 * std::numbers::pi) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

}  // namespace

uint64_t StreamSeed(uint64_t seed, Stream stream, uint64_t a, uint64_t b) {
  uint64_t h = SplitMix64(seed);
  h = SplitMix64(h ^ static_cast<uint64_t>(stream));
  h = SplitMix64(h ^ a);
  return SplitMix64(h ^ (b * 0x2545f4914f6cdd1dull));
}

Rng MakeRng(uint64_t seed, Stream stream, uint64_t a, uint64_t b) { return Rng(StreamSeed(seed, stream, a, b)); }

double Uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double Uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * Uniform01(rng); }

double Normal(Rng& rng, double mean, double sigma) {
  const double u1 = 1.0 - Uniform01(rng);  // (0, 1]: log stays finite
  const double u2 = Uniform01(rng);
  return mean + sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
}

double ClippedNormal(Rng& rng, double mean, double sigma, double clip) {
  for (;;) {
    const double z = Normal(rng, 0, 1);
    if (std::abs(z) <= clip) return mean + sigma * z;
  }
}

GaussianTable::GaussianTable() : table_(65536) {
  double sum2 = 0;
  std::vector<double> q(table_.size());
  for (size_t i = 0; i < q.size(); ++i) {
    q[i] = NormalQuantile((static_cast<double>(i) + 0.5) / static_cast<double>(q.size()));
    sum2 += q[i] * q[i];
  }
  // The bins' midpoints miss the tails: rescale so the variance is exactly 1.
  const double scale = 1 / std::sqrt(sum2 / static_cast<double>(q.size()));
  for (size_t i = 0; i < q.size(); ++i) table_[i] = static_cast<float>(q[i] * scale);
}

const GaussianTable& StandardGaussianTable() {
  static const GaussianTable table;
  return table;
}

}  // namespace hanimcap::synth
