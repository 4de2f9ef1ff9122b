// Written meshes read back by readers we did not write: CGAL's own PLY and OFF readers
// (CGAL::IO::read_polygon_mesh into a Surface_mesh) and, for OBJ, a plain parse here; the
// per-vertex normals and colours of PLY through the project's cloud reader (the properties
// MeshLab, CloudCompare and Open3D look for: nx ny nz, red green blue).
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/IO/polygon_mesh_io.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "sdmvs/geometry/mesh_steps.h"
#include "sdmvs/geometry/surface.h"
#include "sphere_samples.h"
#include "test_support.h"

namespace sdmvs {
namespace {

using Point = CGAL::Simple_cartesian<double>::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

// A sphere mesh with normals and colours (a colour gradient along x).
Mesh PoissonSphere() {
  PointCloud cloud;
  cloud.points = test::SampleSphere(4000, Eigen::Vector3f(1, 2, 3), 0.5f, 31, &cloud.normals);
  for (const Eigen::Vector3f& p : cloud.points) {
    const uint8_t red = static_cast<uint8_t>(std::lround(255 * (p.x() - 0.5f)));
    cloud.colors.push_back({red, 40, static_cast<uint8_t>(255 - red)});
  }
  MeshOptions options;
  Mesh mesh = ReconstructSurface(cloud, options, AverageSpacing(cloud.points, options.spacing_neighbors));
  ComputeVertexNormals(&mesh);
  TransferVertexColors(&mesh, cloud);
  return mesh;
}

// CGAL's reader may renumber vertices; compare as multisets of corner coordinates per face.
std::vector<std::array<float, 9>> FaceCorners(const Mesh& mesh) {
  std::vector<std::array<float, 9>> faces;
  for (const auto& f : mesh.faces) {
    std::array<float, 9> c{};
    for (int k = 0; k < 3; ++k) {
      for (int d = 0; d < 3; ++d) c[static_cast<size_t>(3 * k + d)] = mesh.vertices[f[static_cast<size_t>(k)]][d];
    }
    faces.push_back(c);
  }
  std::sort(faces.begin(), faces.end());
  return faces;
}

std::vector<std::array<float, 9>> FaceCorners(const SurfaceMesh& sm) {
  std::vector<std::array<float, 9>> faces;
  for (auto f : sm.faces()) {
    std::array<float, 9> c{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) {
        for (int d = 0; d < 3; ++d) c[static_cast<size_t>(3 * k + d)] = static_cast<float>(sm.point(v)[d]);
      }
      ++k;
    }
    EXPECT_EQ(k, 3);
    faces.push_back(c);
  }
  std::sort(faces.begin(), faces.end());
  return faces;
}

class MeshReadback : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { mesh_ = new Mesh(PoissonSphere()); }
  static void TearDownTestSuite() { delete mesh_; }
  static Mesh* mesh_;
};
Mesh* MeshReadback::mesh_ = nullptr;

TEST_F(MeshReadback, PlyAndOffReadByCgal) {
  ASSERT_GT(mesh_->faces.size(), 500u);
  const std::string dir = test::TempDir();
  for (const std::string ext : {".ply", ".off"}) {
    const std::string path = dir + "/sphere" + ext;
    WriteMesh(path, *mesh_);
    SurfaceMesh sm;
    ASSERT_TRUE(CGAL::IO::read_polygon_mesh(path, sm)) << path;
    EXPECT_EQ(sm.number_of_vertices(), mesh_->vertices.size()) << ext;
    EXPECT_EQ(sm.number_of_faces(), mesh_->faces.size()) << ext;
    EXPECT_TRUE(CGAL::is_closed(sm)) << ext;
    EXPECT_TRUE(FaceCorners(*mesh_) == FaceCorners(sm)) << ext << ": faces or orientation differ";
  }
}

TEST_F(MeshReadback, PlyHeaderDeclaresUcharIntFaces) {
  const std::string path = test::TempDir() + "/sphere.ply";
  WriteMesh(path, *mesh_);
  std::ifstream in(path, std::ios::binary);
  std::string header, line;
  while (std::getline(in, line) && line != "end_header") header += line + "\n";
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element face " + std::to_string(mesh_->faces.size())), std::string::npos);
  EXPECT_NE(header.find("property list uchar int vertex_indices"), std::string::npos);
}

TEST_F(MeshReadback, PlyVertexNormalsAndColoursReadBack) {
  const std::string path = test::TempDir() + "/sphere.ply";
  WriteMesh(path, *mesh_);
  const PointCloud read = ReadPly(path);  // the vertex element, faces ignored
  ASSERT_EQ(read.points.size(), mesh_->vertices.size());
  ASSERT_EQ(read.normals.size(), mesh_->vertices.size()) << "no nx ny nz";
  ASSERT_EQ(read.colors.size(), mesh_->vertices.size()) << "no red green blue";
  EXPECT_EQ(read.points, mesh_->vertices);
  EXPECT_EQ(read.normals, mesh_->normals);
  EXPECT_EQ(read.colors, mesh_->colors);
  // The normals are the outward unit normals of the sphere; the colours follow the gradient.
  for (size_t v = 0; v < read.points.size(); ++v) {
    const Eigen::Vector3f radial = (read.points[v] - Eigen::Vector3f(1, 2, 3)).normalized();
    EXPECT_GT(read.normals[v].dot(radial), 0.8f) << v;
    EXPECT_NEAR(read.colors[v][0], 255 * (read.points[v].x() - 0.5f), 16.0f) << v;
  }
}

TEST_F(MeshReadback, ObjParsedByHand) {
  const std::string path = test::TempDir() + "/sphere.obj";
  WriteMesh(path, *mesh_);
  std::ifstream in(path);
  std::string line;
  Mesh parsed;
  std::vector<Eigen::Vector3f> colors;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      Eigen::Vector3f v, c;
      s >> v.x() >> v.y() >> v.z() >> c.x() >> c.y() >> c.z();
      parsed.vertices.push_back(v);
      colors.push_back(c);
    } else if (tag == "vn") {
      Eigen::Vector3f n;
      s >> n.x() >> n.y() >> n.z();
      parsed.normals.push_back(n);
    } else if (tag == "f") {
      // "a//a b//b c//c": position and normal index per corner.
      std::array<uint32_t, 3> f{};
      for (uint32_t& i : f) {
        std::string corner;
        s >> corner;
        const size_t slashes = corner.find("//");
        ASSERT_NE(slashes, std::string::npos) << line;
        ASSERT_EQ(corner.substr(0, slashes), corner.substr(slashes + 2)) << line;
        i = static_cast<uint32_t>(std::stoul(corner.substr(0, slashes))) - 1;  // OBJ counts from 1
      }
      parsed.faces.push_back(f);
    }
  }
  ASSERT_EQ(parsed.vertices.size(), mesh_->vertices.size());
  ASSERT_EQ(parsed.faces.size(), mesh_->faces.size());
  EXPECT_EQ(parsed.vertices, mesh_->vertices) << "%.9g must round-trip floats exactly";
  EXPECT_EQ(parsed.normals, mesh_->normals);
  EXPECT_EQ(parsed.faces, mesh_->faces);
  for (size_t v = 0; v < colors.size(); ++v) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(colors[v][k] * 255.0f, mesh_->colors[v][k], 0.01f) << v;
  }
}

}  // namespace
}  // namespace sdmvs
