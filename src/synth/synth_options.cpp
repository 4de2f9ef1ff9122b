// SynthOptions / SynthWriteOptions: validation and printing.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/synth/synthetic_scene.h"

namespace sdmvs {
namespace {

template <typename T>
void RequireRange(const char* name, T value, T lo, T hi, const std::string& why = "") {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream s;
    s << "invalid synth option " << name << " = " << value << ": must be in [" << lo << ", "
      << hi << "]" << (why.empty() ? "" : " (" + why + ")");
    throw Error(s.str());
  }
}

}  // namespace

void SynthOptions::Check() const {
  if (scene != "textured" && scene != "textureless") {
    throw Error("invalid synth option scene = '" + scene +
                "': allowed values are textured, textureless");
  }
  if (backdrop != "room" && backdrop != "sky") {
    throw Error("invalid synth option backdrop = '" + backdrop + "': allowed values are room, sky");
  }
  RequireRange("num_views", num_views, 2, 999, "view names have at most three digits");
  RequireRange("width", width, 8, 8192);
  RequireRange("height", height, 8, 8192);
  if (!std::isfinite(focal) || focal < 0) {
    throw Error("invalid synth option focal = " + std::to_string(focal) +
                ": must be a positive number of pixels, or 0 for 0.9 * width");
  }
  RequireRange("num_sparse_points", num_sparse_points, 0, 10000000);
  RequireRange("gt_surface_points", gt_surface_points, 0, 50000000);
  RequireRange("supersample", supersample, 1, 16);
  RequireRange("weak_texture", weak_texture, 0.0, 0.5);
  RequireRange("view_spacing", view_spacing, 1e-3, 120.0);
  RequireRange("view_spacing * (num_views - 1)", view_spacing * (num_views - 1), 0.0, 120.0,
               "the arc of cameras may span at most 120 degrees");
  RequireRange("ring_radius", ring_radius, 2.0, 4.0, "cameras must stay inside the room");
  RequireRange("camera_height_step", camera_height_step, 0.0, 1.0);
  RequireRange("camera_height", camera_height, 0.2 + 0.5 * camera_height_step,
               3.0 - 0.5 * camera_height_step, "every camera between 0.2 and 3.0 above the floor");
}

void SynthOptions::Print() const {
  std::cout << "SynthOptions:\n"
            << "  scene = " << scene << "\n"
            << "  backdrop = " << backdrop << "\n"
            << "  num_views = " << num_views << "\n"
            << "  width = " << width << "\n"
            << "  height = " << height << "\n"
            << "  focal = " << focal << "\n"
            << "  num_sparse_points = " << num_sparse_points << "\n"
            << "  gt_surface_points = " << gt_surface_points << "\n"
            << "  seed = " << seed << "\n"
            << "  supersample = " << supersample << "\n"
            << "  weak_texture = " << weak_texture << "\n"
            << "  view_spacing = " << view_spacing << "\n"
            << "  ring_radius = " << ring_radius << "\n"
            << "  camera_height = " << camera_height << "\n"
            << "  camera_height_step = " << camera_height_step << "\n";
}

std::vector<int> SynthWriteOptions::SelectedViews(int num_views) const {
  std::vector<int> views;
  if (gt_views == "none") return views;
  if (gt_views == "all") {
    for (int i = 0; i < num_views; ++i) views.push_back(i);
    return views;
  }
  const std::string bad = "invalid synth option gt_views = '" + gt_views +
                          "': expected all, none or comma-separated view indices below " +
                          std::to_string(num_views);
  std::stringstream list(gt_views);
  std::string item;
  while (std::getline(list, item, ',')) {
    if (item.empty() || item.size() > 9 ||
        item.find_first_not_of("0123456789") != std::string::npos) {
      throw Error(bad);
    }
    const int view = std::stoi(item);
    if (view >= num_views) throw Error(bad);
    views.push_back(view);
  }
  if (views.empty() || gt_views.back() == ',') throw Error(bad);
  std::sort(views.begin(), views.end());
  views.erase(std::unique(views.begin(), views.end()), views.end());
  return views;
}

void SynthWriteOptions::Check(int num_views) const { SelectedViews(num_views); }

void SynthWriteOptions::Print() const {
  std::cout << "SynthWriteOptions:\n"
            << "  gt_views = " << gt_views << "\n"
            << "  gt_normals = " << (gt_normals ? "true" : "false") << "\n";
}

}  // namespace sdmvs
