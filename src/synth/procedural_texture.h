// Procedural surface texture for the synthetic scenes. Albedo is a function of the 3-D surface
// position only, so every view sees the same texture at the same surface point (exact
// multi-view photo-consistency). Textured materials are fractal value noise between two
// colours with sharp-edged blobs of a third colour on top; constant patches (world-space
// boxes) and untextured materials give large regions without texture.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace sdmvs::synth {

// An axis-aligned world box inside which a material is one constant colour.
struct ConstantPatch {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();   // scene units
  Eigen::Vector3d max = Eigen::Vector3d::Zero();   // scene units
  Eigen::Vector3d albedo = Eigen::Vector3d::Ones();  // linear reflectance 0..1 per channel
};

struct Material {
  bool textured = true;                 // false: albedo = base everywhere
  Eigen::Vector3d base = Eigen::Vector3d::Constant(0.6);    // reflectance 0..1
  Eigen::Vector3d detail = Eigen::Vector3d::Constant(0.2);  // second noise colour, 0..1
  Eigen::Vector3d blob = Eigen::Vector3d::Constant(0.9);    // colour of the sharp blobs, 0..1
  double cell_size = 0.35;              // scene units: lattice spacing of the coarsest octave
  double blob_threshold = 0.68;         // blobs where a coarse noise (0..1) exceeds this; 1 = none
  uint64_t seed = 0;                    // texture identity (derived from the scene seed)
  std::vector<ConstantPatch> patches;   // untextured regions, first match wins
  double weak_texture = 0;              // untextured materials only: relative albedo variation
                                        // of a fine noise (0 = exactly constant), like the faint
                                        // texture of a real painted wall
};

// Smooth value noise in [0, 1] on an integer lattice (quintic interpolation, C2).
double ValueNoise(const Eigen::Vector3d& p, uint64_t seed);
// Sum of `octaves` value-noise octaves (frequency x2, amplitude x0.6), normalised to [0, 1].
double FractalNoise(const Eigen::Vector3d& p, uint64_t seed, int octaves);
// Reflectance of `material` at world point p, each channel in [0, 1].
Eigen::Vector3d Albedo(const Material& material, const Eigen::Vector3d& p);

}  // namespace sdmvs::synth
