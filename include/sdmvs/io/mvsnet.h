// MVSNet / ACMMP inputs: images/%08d.jpg, cams/%08d_cam.txt, pair.txt.
#pragma once
#include <string>

#include "sdmvs/core/model.h"

namespace sdmvs {

// Reads `root`/cams, `root`/pair.txt and finds `root`/images/<id>.{jpg,png,...}. The cam
// file's `depth_min interval [num [max]]` line sets Model::depth_min/max (max derived as
// min + interval * (num - 1), num defaulting to 192, when absent). Image sizes are read from
// the image headers. Pair entries with score <= 0 are dropped. Throws Error naming the file.
Model ReadMvsnetModel(const std::string& root);

}  // namespace sdmvs
