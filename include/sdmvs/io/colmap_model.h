// COLMAP sparse models: cameras, images, points3D in .txt or .bin (prefer .bin when both
// exist; rigs.* and frames.* are tolerated and ignored). Only PINHOLE and SIMPLE_PINHOLE are
// accepted: other models get an error telling the user to run `colmap image_undistorter`.
#pragma once
#include <string>

#include "sdmvs/core/model.h"

namespace sdmvs {

// Reads the model in `sparse_dir`; image paths become image_dir + "/" + name. Throws Error
// naming the file (and line or byte offset) for missing, truncated or malformed input.
// Camera sizes are taken from cameras.*; images are not opened here.
Model ReadColmapModel(const std::string& sparse_dir, const std::string& image_dir);

// One model file held in memory: `name` is what error messages call it, and its extension
// picks the encoding (".bin" = binary, anything else = text); `bytes` is the file content.
struct ColmapFileBytes {
  std::string name;
  std::string bytes;
};
struct ColmapModelBytes {
  ColmapFileBytes cameras, images, points3D;
};
// The same reader over files already in memory (the path version reads the files and calls
// this; fuzzing and tests call it directly). Same checks and errors.
Model ReadColmapModel(const ColmapModelBytes& files, const std::string& image_dir);

// Writes cameras.txt, images.txt, points3D.txt (one PINHOLE camera per view; image ids are
// view index + 1, point ids index + 1; 2-D observations are the projections of the points).
void WriteColmapModelText(const Model& model, const std::string& sparse_dir);
// Same content in COLMAP's binary layout (cameras.bin, images.bin, points3D.bin).
void WriteColmapModelBinary(const Model& model, const std::string& sparse_dir);

}  // namespace sdmvs
