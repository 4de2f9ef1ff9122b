// Writes the seed corpus fuzz/seeds/<target>/ with the library's own writers (the files the
// tests write and read back), plus the ASCII and big-endian PLY and MVSNet text layouts the
// tests write by hand. Small on purpose: libFuzzer grows the corpus itself.
//   fuzz_make_seeds <output folder>
#include <Eigen/Geometry>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sdmvs/core/dense_map.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"

namespace fs = std::filesystem;

namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Put(const std::string& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir + "/" + name, std::ios::binary) << bytes;
}

// Three views on the companion cameras' 64x48 size, six points seen by two or three views.
sdmvs::Model SmallModel() {
  sdmvs::Model model;
  for (int i = 0; i < 3; ++i) {
    sdmvs::View view;
    view.name = "view_" + std::to_string(i) + ".png";
    view.camera.width = 64;
    view.camera.height = 48;
    view.camera.K << 60, 0, 32, 0, 61, 24, 0, 0, 1;
    view.camera.R = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
    view.camera.t = Eigen::Vector3d(-0.3 * i, 0, 0);
    model.views.push_back(view);
  }
  for (int j = 0; j < 6; ++j) {
    sdmvs::SparsePoint p;
    p.xyz = Eigen::Vector3d(0.1 * j - 0.2, 0.05 * j, 3 + 0.2 * j);
    p.views = j % 2 ? std::vector<int>{0, 1, 2} : std::vector<int>{0, 2};
    model.points.push_back(p);
  }
  return model;
}

sdmvs::PointCloud SmallCloud(bool normals, bool colors) {
  sdmvs::PointCloud cloud;
  for (int i = 0; i < 4; ++i) {
    cloud.points.emplace_back(0.5f * i, 1.0f - i, 2.0f + 0.25f * i);
    if (normals) cloud.normals.emplace_back(0.0f, 0.6f, 0.8f);
    if (colors) cloud.colors.push_back({static_cast<uint8_t>(10 * i), 128, 255});
  }
  return cloud;
}

void PutBigEndianFloat(std::string* out, float v) {
  unsigned char b[4];
  std::memcpy(b, &v, 4);
  for (int k = 3; k >= 0; --k) out->push_back(static_cast<char>(b[k]));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output folder>\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  const std::string tmp = out + "/.tmp";
  fs::create_directories(tmp);

  const sdmvs::Model model = SmallModel();
  sdmvs::WriteColmapModelText(model, tmp);
  sdmvs::WriteColmapModelBinary(model, tmp);
  Put(out + "/colmap_cameras_txt", "written.txt", Slurp(tmp + "/cameras.txt"));
  Put(out + "/colmap_cameras_txt", "simple_pinhole.txt",
      "# CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n7 SIMPLE_PINHOLE 640 480 500 320 240\r\n");
  Put(out + "/colmap_images_txt", "written.txt", Slurp(tmp + "/images.txt"));
  Put(out + "/colmap_points3d_txt", "written.txt", Slurp(tmp + "/points3D.txt"));
  Put(out + "/colmap_cameras_bin", "written.bin", Slurp(tmp + "/cameras.bin"));
  Put(out + "/colmap_images_bin", "written.bin", Slurp(tmp + "/images.bin"));
  Put(out + "/colmap_points3d_bin", "written.bin", Slurp(tmp + "/points3D.bin"));

  const std::string cam =
      "extrinsic\n1 0 0 0.5\n0 0.99999999 0 -1\n0 0 1 2\n0 0 0 1\n\nintrinsic\n"
      "100 0 40.5\n0 101 30.25\n0 0 1\n\n";
  Put(out + "/mvsnet_cam", "min_interval.txt", cam + "2 0.5\n");
  Put(out + "/mvsnet_cam", "min_interval_num_max.txt", cam + "2.5 0.01 100 3.5\n");
  Put(out + "/mvsnet_cam", "no_depth.txt", cam);
  Put(out + "/mvsnet_pair", "pair.txt", "4\n0\n2 2 0.75 1 1249.5\n1\n3 0 10 2 -1 1 5\n2\n2 0 0 1 0.001\n5\n1 0 3.0\n");

  sdmvs::DenseMap depth(5, 4, 1);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = i % 3 ? 1.5f + 0.01f * i : 0.0f;
  sdmvs::WriteDenseMap(tmp + "/depth.bin", depth);
  sdmvs::DenseMap normal(3, 2, 3, 0.57735f);
  sdmvs::WriteDenseMap(tmp + "/normal.bin", normal);
  Put(out + "/dense_map", "depth.bin", Slurp(tmp + "/depth.bin"));
  Put(out + "/dense_map", "normal.bin", Slurp(tmp + "/normal.bin"));

  sdmvs::WritePly(tmp + "/full.ply", SmallCloud(true, true));
  sdmvs::WritePly(tmp + "/xyz.ply", SmallCloud(false, false));
  Put(out + "/ply", "binary_le_full.ply", Slurp(tmp + "/full.ply"));
  Put(out + "/ply", "binary_le_xyz.ply", Slurp(tmp + "/xyz.ply"));
  Put(out + "/ply", "ascii_faces.ply",
      "ply\r\nformat ascii 1.0\r\ncomment by hand\r\nelement vertex 3\r\nproperty float x\r\n"
      "property float y\r\nproperty float z\r\nproperty uchar red\r\nproperty uchar green\r\n"
      "property uchar blue\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\n"
      "end_header\r\n0 0 0 255 0 0\r\n1 0 0 0 255 0\r\n0 1 0.5 0 0 255\r\n3 0 1 2\r\n");
  std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty float x\n"
                   "property float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                   "property float nz\nelement face 1\nproperty list uchar int vertex_indices\n"
                   "end_header\n";
  for (float v : {1.f, 2.f, 3.f, 0.f, 0.f, 1.f, -1.f, 0.5f, 4.f, 1.f, 0.f, 0.f}) PutBigEndianFloat(&be, v);
  be.push_back(2);
  for (char idx : {0, 1}) {  // big-endian int32 vertex indices
    be.append(3, '\0');
    be.push_back(idx);
  }
  Put(out + "/ply", "binary_be_faces.ply", be);

  fs::remove_all(tmp);
  return 0;
}
