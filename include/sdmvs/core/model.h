// Model: the calibrated views of a scene and its sparse points, whatever format they came
// from (COLMAP, MVSNet/ACMMP, Middlebury). Problem: one reference view with its sources.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sdmvs/core/camera.h"

namespace sdmvs {

struct View {
  std::string name;       // image name as the model spells it, e.g. "dslr_images/DSC_0001.JPG"
  std::string path;       // absolute or workspace-relative path of the image file
  Camera camera;          // calibration at the image file's resolution
  // Position among the images of the input model file, which is COLMAP's image order (the
  // image indices of fused.ply.vis); -1 = the view's own index (inputs without such a file).
  int file_order = -1;
};

struct SparsePoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // world position, scene units
  std::vector<int> views;                          // indices into Model::views that observe it
};

struct Model {
  std::vector<View> views;
  std::vector<SparsePoint> points;
  // Optional pair list (MVSNet pair.txt): per view, its sources best first; empty if none.
  std::vector<std::vector<int>> pairs;
  // Optional per-view depth range from the input (MVSNet cams); 0 = not given.
  std::vector<double> depth_min, depth_max;

  int FindView(const std::string& name) const;  // index or -1
};

struct Problem {
  int ref = -1;                 // index into Model::views
  std::vector<int> srcs;        // source view indices, best first
  double depth_min = 0;         // scene units, camera z of ref
  double depth_max = 0;         // scene units
};

}  // namespace sdmvs
