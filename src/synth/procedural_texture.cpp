#include "synth/procedural_texture.h"

#include <algorithm>
#include <cmath>

#include "synth/random.h"

namespace sdmvs::synth {
namespace {

double LatticeValue(int64_t ix, int64_t iy, int64_t iz, uint64_t seed) {
  // Large odd multipliers spread neighbouring lattice points before the full mix.
  const uint64_t key = static_cast<uint64_t>(ix) * 0x9e3779b97f4a7c15ULL ^
                       static_cast<uint64_t>(iy) * 0xc2b2ae3d27d4eb4fULL ^
                       static_cast<uint64_t>(iz) * 0x165667b19e3779f9ULL;
  return UnitFromBits(MixBits(key ^ seed));
}

double Fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

double Lerp(double a, double b, double t) { return a + (b - a) * t; }

}  // namespace

double ValueNoise(const Eigen::Vector3d& p, uint64_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
             iz = static_cast<int64_t>(fz);
  const double tx = Fade(p.x() - fx), ty = Fade(p.y() - fy), tz = Fade(p.z() - fz);
  double plane[2];
  for (int dz = 0; dz < 2; ++dz) {
    const double v00 = LatticeValue(ix, iy, iz + dz, seed);
    const double v10 = LatticeValue(ix + 1, iy, iz + dz, seed);
    const double v01 = LatticeValue(ix, iy + 1, iz + dz, seed);
    const double v11 = LatticeValue(ix + 1, iy + 1, iz + dz, seed);
    plane[dz] = Lerp(Lerp(v00, v10, tx), Lerp(v01, v11, tx), ty);
  }
  return Lerp(plane[0], plane[1], tz);
}

double FractalNoise(const Eigen::Vector3d& p, uint64_t seed, int octaves) {
  double sum = 0, norm = 0, amplitude = 1, frequency = 1;
  for (int o = 0; o < octaves; ++o) {
    // Each octave gets its own lattice so octaves do not line up at the origin.
    sum += amplitude * ValueNoise(p * frequency, MixBits(seed + static_cast<uint64_t>(o) + 1));
    norm += amplitude;
    amplitude *= 0.6;  // more than 1/f: keeps detail at the finest octave for matching
    frequency *= 2.0;
  }
  return sum / norm;
}

Eigen::Vector3d Albedo(const Material& material, const Eigen::Vector3d& p) {
  for (const ConstantPatch& patch : material.patches) {
    if ((p.array() >= patch.min.array()).all() && (p.array() <= patch.max.array()).all()) {
      return patch.albedo;
    }
  }
  if (!material.textured) {
    if (material.weak_texture <= 0) return material.base;
    const double n = FractalNoise(p / 0.06, MixBits(material.seed ^ 0x3eadULL), 3);
    return material.base * (1.0 + material.weak_texture * (2.0 * n - 1.0));
  }
  const Eigen::Vector3d q = p / material.cell_size;
  // A sum of octaves has most of its mass near 0.5; stretch it to use the colour range.
  const double n = std::clamp(0.5 + 2.2 * (FractalNoise(q, material.seed, 4) - 0.5), 0.0, 1.0);
  Eigen::Vector3d albedo = material.base + (material.detail - material.base) * n;
  // Blobs: a hard threshold on a coarser noise field gives crisp, antialiased-only edges.
  const double blob_noise = FractalNoise(q * 0.8, MixBits(material.seed ^ 0xb10bULL), 2);
  if (blob_noise > material.blob_threshold) albedo = material.blob;
  return albedo;
}

}  // namespace sdmvs::synth
