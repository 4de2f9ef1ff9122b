// Image pyramid / mipmap chain (DESIGN §3.1): level l of a W x H gray image has
// floor(W / 2^l) x floor(H / 2^l) pixels, each the mean of the 2 x 2 block below it, so a level-l
// continuous coordinate is the level-0 one divided by 2^l. All levels of a view are stored back
// to back in one array (4/3 of level 0 at most): the kernels read every level of every view of
// a problem from one upload.
#pragma once
#include <cstddef>
#include <vector>

namespace sdmvs {

struct PyramidLevel {
  int width = 0;
  int height = 0;
  size_t offset = 0;  // into the packed array, floats
};

struct Pyramid {
  std::vector<PyramidLevel> levels;
  std::vector<float> data;  // all levels back to back
};

// Sizes and offsets of levels 0..num_levels-1 of a width x height image, without the data;
// BuildPyramid lays its levels out exactly so, and PatchMatch's memory estimate uses it.
std::vector<PyramidLevel> PyramidLevels(int width, int height, int num_levels);
// Floats of all those levels together.
size_t PyramidFloats(int width, int height, int num_levels);

// Levels 0..num_levels-1 of `gray` (width x height, row-major). A level whose side would be 0
// is clamped to 1 pixel.
Pyramid BuildPyramid(const float* gray, int width, int height, int num_levels);

}  // namespace sdmvs
