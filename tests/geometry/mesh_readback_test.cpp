// Written meshes read back by readers we did not write: CGAL's own PLY and OFF readers
// (CGAL::IO::read_polygon_mesh into a Surface_mesh) and, for OBJ, a plain parse here.
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/IO/polygon_mesh_io.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "sdmvs/geometry/surface.h"
#include "sphere_samples.h"
#include "test_support.h"

namespace sdmvs {
namespace {

using Point = CGAL::Simple_cartesian<double>::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

Mesh PoissonSphere() {
  PointCloud cloud;
  cloud.points = test::SampleSphere(4000, Eigen::Vector3f(1, 2, 3), 0.5f, 31, &cloud.normals);
  MeshOptions options;
  return ReconstructSurface(cloud, options, AverageSpacing(cloud.points, options.spacing_neighbors));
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

TEST_F(MeshReadback, ObjParsedByHand) {
  const std::string path = test::TempDir() + "/sphere.obj";
  WriteMesh(path, *mesh_);
  std::ifstream in(path);
  std::string line;
  Mesh parsed;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      Eigen::Vector3f v;
      s >> v.x() >> v.y() >> v.z();
      parsed.vertices.push_back(v);
    } else if (tag == "f") {
      std::array<uint32_t, 3> f{};
      s >> f[0] >> f[1] >> f[2];
      for (auto& i : f) i -= 1;  // OBJ counts from 1
      parsed.faces.push_back(f);
    }
  }
  ASSERT_EQ(parsed.vertices.size(), mesh_->vertices.size());
  ASSERT_EQ(parsed.faces.size(), mesh_->faces.size());
  EXPECT_EQ(parsed.vertices, mesh_->vertices) << "%.9g must round-trip floats exactly";
  EXPECT_EQ(parsed.faces, mesh_->faces);
}

}  // namespace
}  // namespace sdmvs
