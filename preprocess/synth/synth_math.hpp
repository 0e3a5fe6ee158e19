// Small numerical helpers shared by the artery generators (patients and tree): degrees,
// smoothstep, the polynomial smooth minimum and the hashed value-noise field.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "preprocess/synth/artery.hpp"

namespace pulmo::synth {

constexpr double pi = 3.14159265358979323846;
inline double rad(double deg) { return deg * pi / 180.0; }

inline double smoothstep(double a, double b, double x) {
  if (b <= a) return x < a ? 0.0 : 1.0;
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Polynomial smooth minimum: equals min(a, b) when |a - b| >= k, otherwise rounds the
// junction with a fillet of about k (no crease where two tubes meet).
inline double smooth_min(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

// Smooth random field of unit standard deviation and correlation length `spacing`:
// Gaussian values on a lattice (hashed from the seed, so no storage), blended with
// smoothstep weights. Added to the lumen function it roughens the iso-surface like a
// segmentation's voxel noise, and an iso-surface can never fold or self-intersect.
class ValueNoise {
 public:
  ValueNoise(double spacing, long seed) : spacing_(spacing), seed_(static_cast<uint64_t>(seed)) {
    std::mt19937_64 rng(seed_ + 17);
    std::uniform_real_distribution<double> uniform(0, 100);
    double sq = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const double v = raw(Vec3(uniform(rng), uniform(rng), uniform(rng)));
      sq += v * v;
    }
    scale_ = 1.0 / std::sqrt(sq / n);
  }
  double operator()(const Vec3& x) const { return scale_ * raw(x); }

 private:
  static uint64_t mix(uint64_t z) {  // splitmix64
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double gaussian(long i, long j, long k) const {
    uint64_t h = mix(seed_ ^ mix(static_cast<uint64_t>(i) ^ mix(static_cast<uint64_t>(j) ^ mix(static_cast<uint64_t>(k)))));
    const double u1 = (static_cast<double>(h >> 11) + 0.5) / 9007199254740992.0;
    h = mix(h);
    const double u2 = (static_cast<double>(h >> 11) + 0.5) / 9007199254740992.0;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * pi * u2);
  }
  double raw(const Vec3& x) const {
    const Vec3 q = x / spacing_;
    const long i = static_cast<long>(std::floor(q.x())), j = static_cast<long>(std::floor(q.y())),
               k = static_cast<long>(std::floor(q.z()));
    const double wx = smoothstep(0, 1, q.x() - i), wy = smoothstep(0, 1, q.y() - j), wz = smoothstep(0, 1, q.z() - k);
    double v = 0;
    for (int c = 0; c < 8; ++c) {
      const int a = c & 1, b = (c >> 1) & 1, d = (c >> 2) & 1;
      v += (a ? wx : 1 - wx) * (b ? wy : 1 - wy) * (d ? wz : 1 - wz) * gaussian(i + a, j + b, k + d);
    }
    return v;
  }
  double spacing_, scale_ = 1;
  uint64_t seed_;
};

// Blend radii of the root and the pulmonary bifurcation in the lumen function (mm).
struct Blends {
  double sinus, carina, bifurcation;
};
inline Blends blends_of(const ArteryShape& s) {
  return {std::min(2.5, s.sinus_bulge), 0.75 * s.blend_radius, s.blend_radius};
}

}  // namespace pulmo::synth
