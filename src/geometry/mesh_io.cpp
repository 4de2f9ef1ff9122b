// Mesh files: PLY (binary little-endian, `list uchar int vertex_indices`), OBJ and OFF
// writers; reading goes through CGAL's polygon-soup readers (polygon_soup_read.cpp).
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
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (uint32_t v : mesh.faces[f]) {
      Require(v < mesh.vertices.size(), "cannot write '" + path + "': face " + std::to_string(f) +
                                            " uses vertex " + std::to_string(v) + " of " +
                                            std::to_string(mesh.vertices.size()));
    }
  }
}

std::string EncodePly(const Mesh& mesh) {
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by sdmvs\n"
         << "element vertex " << mesh.vertices.size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "element face " << mesh.faces.size() << "\n"
         << "property list uchar int vertex_indices\nend_header\n";
  std::string bytes = header.str();
  bytes.reserve(bytes.size() + mesh.vertices.size() * 12 + mesh.faces.size() * 13);
  for (const Eigen::Vector3f& v : mesh.vertices) {
    for (int k = 0; k < 3; ++k) binary::Append<float>(&bytes, v[k]);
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

std::string EncodeObj(const Mesh& mesh) {
  std::string text = "# written by sdmvs\n";
  for (const Eigen::Vector3f& v : mesh.vertices) AppendCoordinates(&text, "v ", v);
  for (const auto& face : mesh.faces) AppendFace(&text, "f ", face, 1);  // OBJ counts from 1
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
