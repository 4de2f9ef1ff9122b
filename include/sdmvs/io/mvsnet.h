// MVSNet / ACMMP inputs: images/%08d.jpg, cams/%08d_cam.txt, pair.txt.
#pragma once
#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "sdmvs/core/model.h"

namespace sdmvs {

// Reads `root`/cams, `root`/pair.txt and finds `root`/images/<id>.{jpg,png,...}. The cam
// file's `depth_min interval [num [max]]` line sets Model::depth_min/max (max derived as
// min + interval * (num - 1), num defaulting to 192, when absent). Image sizes are read from
// the image headers. Pair entries with score <= 0 are dropped. Throws Error naming the file.
Model ReadMvsnetModel(const std::string& root);

// The two readers ReadMvsnetModel is made of, over streams (it opens the files and calls them;
// fuzzing and tests pass an std::istringstream); `name` is what error messages call the input.
//
// One cams/<id>_cam.txt: the pose and K (the image size is left 0, it comes from the image,
// and the camera is not Check()ed without it) and the depth range (both 0 when absent).
struct MvsnetCam {
  Camera camera;
  double depth_min = 0;  // scene units
  double depth_max = 0;  // scene units
};
MvsnetCam ReadMvsnetCam(std::istream& in, const std::string& name);
// pair.txt for views whose numeric ids are view_ids (view i has id view_ids[i]): per view
// index, its source view indices best first (score <= 0 and self-pairs dropped).
std::vector<std::vector<int>> ReadMvsnetPairs(std::istream& in, const std::string& name,
                                              const std::vector<int64_t>& view_ids);

}  // namespace sdmvs
