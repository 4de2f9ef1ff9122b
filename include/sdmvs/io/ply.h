// PLY point clouds: binary little-endian writer (vertex element only: x y z nx ny nz red green
// blue) with COLMAP's .vis side file, and a reader for ascii / binary LE / binary BE vertex
// clouds (faces ignored) used by evaluation and tests.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sdmvs {

struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;                 // empty or same size as points
  std::vector<std::array<uint8_t, 3>> colors;           // empty or same size as points
  std::vector<std::vector<uint32_t>> visibility;        // empty or same size: view indices
};

void WritePly(const std::string& path, const PointCloud& cloud);       // atomic
// Writes path (+ ".vis" when cloud.visibility is not empty): uint64 count, then per point
// uint32 n and n uint32 view indices (COLMAP's fused.ply.vis layout). Atomic.
void WritePlyVisibility(const std::string& path, const PointCloud& cloud);
PointCloud ReadPly(const std::string& path);  // throws Error naming path
// The vertex count the header of the PLY at `path` declares (0 without a vertex element), read
// from the header alone; throws Error naming path when there is no valid header. The body is
// not checked: ReadPly does that.
uint64_t ReadPlyVertexCount(const std::string& path);
// The same over a file's bytes already in memory (the path version reads the file and calls
// this; fuzzing and tests call it directly); `name` is what error messages call it.
PointCloud ReadPlyFromBytes(const std::string& bytes, const std::string& name);
std::vector<std::vector<uint32_t>> ReadPlyVisibility(const std::string& vis_path);

// Keeps the points i with keep[i] != 0 (keep has one entry per point), in order, with their
// normals, colours and views.
void KeepPoints(PointCloud* cloud, const std::vector<uint8_t>& keep);

}  // namespace sdmvs
