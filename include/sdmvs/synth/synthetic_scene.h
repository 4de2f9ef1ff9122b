// Synthetic scenes with exact ground truth (apps/sdmvs-synth): procedurally textured planes, a
// box and a sphere, some large untextured regions, seen by a ring of cameras. Written as a
// COLMAP workspace plus GT depth/normal maps, instance label maps and the GT surface.
//
// World frame: z up, the floor is the plane z = 0, the back wall the plane y = -1.6; the
// objects (about 1 unit across) stand near the origin inside a closed room x in [-4, 4],
// y in [-1.6, 4.6], z in [0, 3.2], so every camera ray hits a surface. Cameras sit on an arc
// of radius ring_radius around the +y axis, all looking at (0, 0, 0.35). Each plane (floor,
// ceiling, every wall, every box face) and the sphere is its own instance; the label names
// are in SynthScene::label_names (index = label id, 0 = nothing hit, which happens only with
// backdrop = sky).
//
// backdrop = sky opens the room like an outdoor scene: no ceiling, every wall only
// kSkyWallHeight high (a facade's roof line against the sky), and rays that miss every
// surface see a smooth, untextured sky (brighter towards the horizon, like an overcast day):
// GT depth 0, label 0, and no sparse points there, as SfM finds none in a sky.
#pragma once
#include <array>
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
  double weak_texture = 0;         // relative albedo variation on untextured surfaces, 0..0.5
                                   // (0 = exactly constant; 0.03 ~ +-3 % like a painted wall)
  double view_spacing = 9;         // degrees between neighbouring cameras; whole arc <= 120
  double ring_radius = 3.5;        // scene units, horizontal distance camera -> look-at point
  double camera_height = 1.6;      // scene units above the floor (mean over the views)
  double camera_height_step = 0.3; // scene units: odd views sit this much higher than even ones
  std::string backdrop = "room";   // room (closed) | sky (open above the walls; see above)

  void Check() const;
  void Print() const;
};

// What WriteSyntheticScene writes besides images, masks, sparse/ and gt/surface.ply.
struct SynthWriteOptions {
  std::string gt_views = "all";  // all | none | comma-separated view indices ("0,4"):
                                 // views whose gt/<name>.depth.bin (and .normal.bin) are written
  bool gt_normals = true;        // also write gt/<name>.normal.bin for those views

  // Throws Error naming gt_views when it is malformed or names a view >= num_views.
  void Check(int num_views) const;
  void Print() const;
  // The view indices gt_views selects, ascending.
  std::vector<int> SelectedViews(int num_views) const;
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
  // Added by synth: per surface sample its shaded colour and instance id, and the name of
  // every instance id ("floor", "box.+x", "sphere", ...; label_names[0] = "none").
  std::vector<std::array<uint8_t, 3>> surface_colors;
  std::vector<uint16_t> surface_labels;
  std::vector<std::string> label_names;
  double visible_surface_area = 0;  // scene units^2 seen by >= 1 view (Monte-Carlo estimate)
};

SynthScene RenderSyntheticScene(const SynthOptions& options);

// Writes <dir>/images/*.png, sparse/{cameras,images,points3D}.txt, masks/*.png (16-bit),
// gt/<name>.depth.bin, gt/<name>.normal.bin, gt/surface.ply.
// Mask file names follow DESIGN.md §2: masks/<image name>.png (masks/view_00.png.png), like
// COLMAP's mask_path. Also gt/labels.txt ("<id> <name>" per line).
void WriteSyntheticScene(const SynthScene& scene, const std::string& dir);
void WriteSyntheticScene(const SynthScene& scene, const std::string& dir,
                         const SynthWriteOptions& options);

}  // namespace sdmvs
