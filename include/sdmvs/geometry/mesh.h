// Mesh: an indexed triangle mesh (what surface reconstruction returns and mesh files hold).
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace sdmvs {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<uint32_t, 3>> faces;   // vertex indices, counter-clockwise = front
  // Per vertex, empty or one per vertex: unit normals (the front side) and colours (from the
  // cloud), so that viewers show a lit, coloured surface.
  std::vector<Eigen::Vector3f> normals;
  std::vector<std::array<uint8_t, 3>> colors;
};

}  // namespace sdmvs
