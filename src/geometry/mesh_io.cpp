// Mesh files: PLY (binary little-endian, per-vertex normals and colours, `list uchar int
// vertex_indices`), OBJ (normals and colours too) and OFF (positions only) writers; reading goes
// through CGAL's polygon-soup readers (polygon_soup_read.cpp).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "geometry/cgal_steps.h"
#include "sdmvs/core/error.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/util/atomic_file.h"
#include "util/binary_io.h"

namespace sdmvs {
namespace {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void CheckMesh(const std::string& path, const Mesh& mesh) {
  Require(mesh.vertices.size() <= static_cast<size_t>(INT32_MAX),
          "cannot write '" + path + "': too many vertices for 32-bit indices");
  Require(mesh.normals.empty() || mesh.normals.size() == mesh.vertices.size(),
          "cannot write '" + path + "': " + std::to_string(mesh.normals.size()) + " normals for " +
              std::to_string(mesh.vertices.size()) + " vertices");
  Require(mesh.colors.empty() || mesh.colors.size() == mesh.vertices.size(),
          "cannot write '" + path + "': " + std::to_string(mesh.colors.size()) + " colours for " +
              std::to_string(mesh.vertices.size()) + " vertices");
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (uint32_t v : mesh.faces[f]) {
      Require(v < mesh.vertices.size(), "cannot write '" + path + "': face " + std::to_string(f) +
                                            " uses vertex " + std::to_string(v) + " of " +
                                            std::to_string(mesh.vertices.size()));
    }
  }
}

// Vertex properties in the order of fused.ply (x y z nx ny nz red green blue), which every
// viewer that reads COLMAP's clouds also reads on a mesh's vertices.
std::string EncodePly(const Mesh& mesh) {
  const bool normals = !mesh.normals.empty(), colors = !mesh.colors.empty();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by sdmvs\n"
         << "element vertex " << mesh.vertices.size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n";
  if (normals) header << "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header << "element face " << mesh.faces.size() << "\n"
         << "property list uchar int vertex_indices\nend_header\n";
  std::string bytes = header.str();
  bytes.reserve(bytes.size() + mesh.vertices.size() * (12 + (normals ? 12 : 0) + (colors ? 3 : 0)) +
                mesh.faces.size() * 13);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) binary::Append<float>(&bytes, mesh.vertices[i][k]);
    if (normals) {
      for (int k = 0; k < 3; ++k) binary::Append<float>(&bytes, mesh.normals[i][k]);
    }
    if (colors) {
      for (int k = 0; k < 3; ++k) binary::Append<uint8_t>(&bytes, mesh.colors[i][k]);
    }
  }
  for (const auto& face : mesh.faces) {
    binary::Append<uint8_t>(&bytes, 3);
    for (uint32_t v : face) binary::Append<int32_t>(&bytes, static_cast<int32_t>(v));
  }
  return bytes;
}

// "%.9g" keeps every float exactly.
void AppendCoordinates(std::string* out, const char* prefix, const Eigen::Vector3f& v) {
  char line[96];
  const int n = std::snprintf(line, sizeof(line), "%s%.9g %.9g %.9g\n", prefix, v.x(), v.y(), v.z());
  out->append(line, static_cast<size_t>(n));
}

void AppendFace(std::string* out, const char* prefix, const std::array<uint32_t, 3>& f,
                uint32_t base) {
  char line[64];
  const int n = std::snprintf(line, sizeof(line), "%s%u %u %u\n", prefix, f[0] + base, f[1] + base,
                              f[2] + base);
  out->append(line, static_cast<size_t>(n));
}

// Colours as the widespread "v x y z r g b" extension (0..1; MeshLab, Open3D and CloudCompare
// read it), normals as "vn" lines, one per vertex, named by "f a//a b//b c//c".
std::string EncodeObj(const Mesh& mesh) {
  std::string text = "# written by sdmvs\n";
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f& v = mesh.vertices[i];
    if (mesh.colors.empty()) {
      AppendCoordinates(&text, "v ", v);
      continue;
    }
    const std::array<uint8_t, 3>& c = mesh.colors[i];
    char line[160];
    const int n = std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g %.6g %.6g %.6g\n", v.x(), v.y(),
                                v.z(), c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    text.append(line, static_cast<size_t>(n));
  }
  for (const Eigen::Vector3f& n : mesh.normals) AppendCoordinates(&text, "vn ", n);
  for (const auto& face : mesh.faces) {
    if (mesh.normals.empty()) {
      AppendFace(&text, "f ", face, 1);  // OBJ counts from 1
      continue;
    }
    char line[96];
    const int n = std::snprintf(line, sizeof(line), "f %u//%u %u//%u %u//%u\n", face[0] + 1,
                                face[0] + 1, face[1] + 1, face[1] + 1, face[2] + 1, face[2] + 1);
    text.append(line, static_cast<size_t>(n));
  }
  return text;
}

std::string EncodeOff(const Mesh& mesh) {
  std::string text = "OFF\n" + std::to_string(mesh.vertices.size()) + " " +
                     std::to_string(mesh.faces.size()) + " 0\n";
  for (const Eigen::Vector3f& v : mesh.vertices) AppendCoordinates(&text, "", v);
  for (const auto& face : mesh.faces) AppendFace(&text, "3 ", face, 0);
  return text;
}

}  // namespace

void WriteMesh(const std::string& path, const Mesh& mesh) {
  const std::string ext = LowerExtension(path);
  Require(ext == ".ply" || ext == ".obj" || ext == ".off",
          "cannot write mesh '" + path + "': the extension must be .ply, .obj or .off");
  CheckMesh(path, mesh);
  const std::string bytes = ext == ".ply" ? EncodePly(mesh) : ext == ".obj" ? EncodeObj(mesh)
                                                                              : EncodeOff(mesh);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

Mesh ReadMesh(const std::string& path) {
  const std::string ext = LowerExtension(path);
  Require(ext == ".ply" || ext == ".obj" || ext == ".off",
          "cannot read mesh '" + path + "': the extension must be .ply, .obj or .off");
  return geometry_internal::ReadPolygonSoup(path);
}

bool FileHasFaces(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".obj" || ext == ".off") return true;
  std::ifstream in(path, std::ios::binary);
  Require(static_cast<bool>(in), "cannot read '" + path + "': cannot open the file");
  std::string line;
  // The header is ASCII; stop at end_header (a sane header is far below 1000 lines).
  for (int i = 0; i < 1000 && std::getline(in, line); ++i) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "end_header") break;
    std::istringstream words(line);
    std::string keyword, element;
    long long count = 0;
    if (words >> keyword >> element >> count && keyword == "element" && element == "face") {
      return count > 0;
    }
  }
  return false;
}

}  // namespace sdmvs
