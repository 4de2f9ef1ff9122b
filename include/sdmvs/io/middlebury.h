// Middlebury multi-view `*_par.txt`: a count, then `name k11..k33 r11..r33 t1 t2 t3` per view.
#pragma once
#include <string>

#include "sdmvs/core/model.h"

namespace sdmvs {

// Reads `par_file`; image paths are image_dir/name. Image sizes come from the image headers.
Model ReadMiddleburyModel(const std::string& par_file, const std::string& image_dir);

}  // namespace sdmvs
