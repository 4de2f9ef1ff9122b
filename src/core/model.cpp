#include "sdmvs/core/model.h"

namespace sdmvs {

int Model::FindView(const std::string& name) const {
  for (size_t i = 0; i < views.size(); ++i) {
    if (views[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace sdmvs
