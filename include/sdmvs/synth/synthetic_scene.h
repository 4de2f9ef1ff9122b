// Synthetic scenes with exact ground truth (apps/sdmvs-synth): procedurally textured planes, a
// box and a sphere, some large untextured regions, seen by a ring of cameras. Written as a
// COLMAP workspace plus GT depth/normal maps, instance label maps and the GT surface.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/core/dense_map.h"
#include "sdmvs/core/model.h"

namespace sdmvs {

struct SynthOptions {
  std::string scene = "textured";  // textured | textureless
  int num_views = 8;               // cameras on a ring, 5..12 typical
  int width = 320;                 // pixels
  int height = 240;                // pixels
  double focal = 0;                // pixels; 0 = 0.9 * width
  int num_sparse_points = 600;     // sparse points sampled from the GT surface
  int gt_surface_points = 200000;  // points of gt/surface.ply
  uint64_t seed = 1;               // texture and sampling RNG
  int supersample = 3;             // per axis, for antialiased rendering

  void Check() const;
  void Print() const;
};

struct SynthView {
  std::string name;            // "view_00.png"
  Camera camera;
  std::vector<uint8_t> rgb;    // width * height * 3
  DenseMap depth;              // camera-z depth, 0 where no surface
  DenseMap normal;             // camera-frame unit normals (3 channels)
  std::vector<uint16_t> labels;  // instance id per pixel, 0 = background/none
};

struct SynthScene {
  std::vector<SynthView> views;
  Model model;                 // views + sparse points (with visibility)
  std::vector<Eigen::Vector3f> surface_points;   // GT surface samples
  std::vector<Eigen::Vector3f> surface_normals;
};

SynthScene RenderSyntheticScene(const SynthOptions& options);

// Writes <dir>/images/*.png, sparse/{cameras,images,points3D}.txt, masks/*.png (16-bit),
// gt/<name>.depth.bin, gt/<name>.normal.bin, gt/surface.ply.
void WriteSyntheticScene(const SynthScene& scene, const std::string& dir);

}  // namespace sdmvs
