// COLMAP dense-map container: ASCII "W&H&C&" then W*H*C little-endian float32, planar.
#pragma once
#include <istream>
#include <string>

#include "sdmvs/core/dense_map.h"

namespace sdmvs {

DenseMap ReadDenseMap(const std::string& path);                 // throws Error naming path
// The same from a seekable stream (the path version opens the file and calls this; fuzzing
// and tests pass an std::istringstream); `name` is what error messages call it.
DenseMap ReadDenseMap(std::istream& in, const std::string& name);
void WriteDenseMap(const std::string& path, const DenseMap& map);  // atomic (tmp + rename)
// True when `path` exists and its header and size are consistent (used for resume).
bool IsValidDenseMap(const std::string& path);
// Same, and the map must be width x height x channels (resume: a map of another size is stale).
bool IsValidDenseMap(const std::string& path, int width, int height, int channels);

}  // namespace sdmvs
