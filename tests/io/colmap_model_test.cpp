// COLMAP sparse models: text and binary round trips, byte stability, the shared scenes.
#include "sdmvs/io/colmap_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "test_support.h"

namespace sdmvs {
namespace {

// Four cameras on a ring looking at the origin, and points near it seen by 2-4 views each.
Model MakeRingModel() {
  Model model;
  for (int i = 0; i < 4; ++i) {
    View v;
    v.name = "sub/view_" + std::to_string(i) + ".png";
    v.path = "imgs/" + v.name;
    Camera& c = v.camera;
    c.width = 640 + 16 * i;
    c.height = 480 - 8 * i;
    c.K << 500.125 + i, 0, 320.5 + 0.25 * i, 0, 501.75 - i, 240.5 - 0.5 * i, 0, 0, 1;
    const double angle = 0.6 * i + 0.1;
    const Eigen::Vector3d centre(2 * std::sin(angle), 0.3 * i - 0.4, -2 * std::cos(angle));
    // Look at the origin: camera z towards the origin, y roughly down.
    const Eigen::Vector3d z = (-centre).normalized();
    const Eigen::Vector3d x = Eigen::Vector3d(0, 1, 0).cross(z).normalized();
    const Eigen::Vector3d y = z.cross(x);
    c.R.row(0) = x;
    c.R.row(1) = y;
    c.R.row(2) = z;
    c.t = -c.R * centre;
    model.views.push_back(v);
  }
  for (int j = 0; j < 25; ++j) {
    SparsePoint p;
    p.xyz = Eigen::Vector3d(0.03 * (j % 5) - 0.06, 0.02 * (j / 5) - 0.05, 0.01 * ((j * 7) % 11) - 0.05);
    for (int v = 0; v < 4; ++v) {
      if ((j + v) % 3 != 0) p.views.push_back(v);
    }
    model.points.push_back(p);
  }
  return model;
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Exact equality for everything the file stores exactly; R within a tolerance because it
// passes through a quaternion (a few ulps; 0 between two reads of the same file content).
void ExpectSameModel(const Model& a, const Model& b, double rotation_tolerance) {
  ASSERT_EQ(a.views.size(), b.views.size());
  for (size_t i = 0; i < a.views.size(); ++i) {
    const Camera& ca = a.views[i].camera;
    const Camera& cb = b.views[i].camera;
    EXPECT_EQ(a.views[i].name, b.views[i].name);
    EXPECT_EQ(ca.width, cb.width);
    EXPECT_EQ(ca.height, cb.height);
    EXPECT_EQ(ca.K, cb.K) << "view " << i;
    EXPECT_EQ(ca.t, cb.t) << "view " << i;
    EXPECT_LE((ca.R - cb.R).cwiseAbs().maxCoeff(), rotation_tolerance) << "view " << i;
  }
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t j = 0; j < a.points.size(); ++j) {
    EXPECT_EQ(a.points[j].xyz, b.points[j].xyz) << "point " << j;
    EXPECT_EQ(a.points[j].views, b.points[j].views) << "point " << j;
  }
}

TEST(ColmapModel, TextRoundTrip) {
  const Model model = MakeRingModel();
  const std::string root = test::TempDir();
  const std::string dir = root + "/sparse";  // the writer creates it
  WriteColmapModelText(model, dir);
  const Model back = ReadColmapModel(dir, "imgs");
  ExpectSameModel(model, back, 1e-14);
  EXPECT_EQ(back.views[2].path, "imgs/sub/view_2.png");
  EXPECT_TRUE(back.pairs.empty());
  EXPECT_TRUE(back.depth_min.empty());
  // Writing the read-back model again gives the same files.
  const std::string dir2 = root + "/again";
  WriteColmapModelText(back, dir2);
  for (const char* f : {"cameras.txt", "images.txt", "points3D.txt"}) {
    EXPECT_EQ(FileBytes(dir + "/" + f), FileBytes(dir2 + "/" + f)) << f;
  }
}

TEST(ColmapModel, TextThenBinaryRoundTripAndByteStability) {
  const Model model = MakeRingModel();
  const std::string root = test::TempDir();
  WriteColmapModelText(model, root + "/text");
  const Model from_text = ReadColmapModel(root + "/text", "");
  WriteColmapModelBinary(from_text, root + "/bin1");
  const Model from_bin = ReadColmapModel(root + "/bin1", "");
  ExpectSameModel(from_text, from_bin, 0.0);  // identical quaternion, identical R
  ExpectSameModel(model, from_bin, 1e-14);
  WriteColmapModelBinary(from_bin, root + "/bin2");
  for (const char* f : {"cameras.bin", "images.bin", "points3D.bin"}) {
    const std::string a = FileBytes(root + "/bin1/" + f);
    EXPECT_FALSE(a.empty());
    EXPECT_EQ(a, FileBytes(root + "/bin2/" + f)) << f;
  }
  // cameras.bin layout: uint64 count, then uint32 id = 1, int32 model = 1 (PINHOLE), ...
  const std::string cams = FileBytes(root + "/bin1/cameras.bin");
  ASSERT_EQ(cams.size(), 8u + 4 * (4 + 4 + 8 + 8 + 4 * 8));
  EXPECT_EQ(cams[0], 4);
  EXPECT_EQ(cams[8], 1);
  EXPECT_EQ(cams[12], 1);
  EXPECT_EQ(static_cast<unsigned char>(cams[16]), 640 & 0xFF);
  EXPECT_EQ(static_cast<unsigned char>(cams[17]), 640 >> 8);
}

TEST(ColmapModel, ObservationsAreProjections) {
  // The writer's images.txt lists, per view, the projection of each observed point.
  const Model model = MakeRingModel();
  const std::string dir = test::TempDir();
  WriteColmapModelText(model, dir);
  std::ifstream in(dir + "/images.txt");
  std::string line;
  while (std::getline(in, line) && line[0] == '#') {
  }
  // First image line consumed; next is its 2-D points.
  std::getline(in, line);
  std::istringstream s(line);
  double x, y;
  long id;
  ASSERT_TRUE(static_cast<bool>(s >> x >> y >> id));
  // View 0 sees point j when (j + 0) % 3 != 0: the first is point index 1 (id 2).
  EXPECT_EQ(id, 2);
  const Eigen::Vector2d uv = model.views[0].camera.Project(model.points[1].xyz);
  EXPECT_NEAR(x, uv.x(), 1e-9);
  EXPECT_NEAR(y, uv.y(), 1e-9);
}

TEST(ColmapModel, PrefersBinaryAndIgnoresRigs) {
  const Model model = MakeRingModel();
  const std::string dir = test::TempDir();
  WriteColmapModelBinary(model, dir);
  // A conflicting text model next to it must be ignored.
  Model other = model;
  other.views.resize(2);
  other.points.clear();
  WriteColmapModelText(other, dir);
  std::ofstream(dir + "/rigs.txt") << "# rigs\n1 2 garbage\n";
  std::ofstream(dir + "/frames.bin") << "garbage";
  EXPECT_EQ(ReadColmapModel(dir, "").views.size(), 4u);
}

TEST(ColmapModel, ToleratesEmptyPointLinesAndSharedCameras) {
  const std::string dir = test::TempDir();
  std::ofstream(dir + "/cameras.txt") << "# c\n7 SIMPLE_PINHOLE 100 80 90 50 40\n";
  // Image 5 before image 3 (sorted on read); image 3's points line is empty; no trailing line
  // after the last image.
  std::ofstream(dir + "/images.txt")
      << "# i\n5 1 0 0 0 0 0 1 7 b.png\n10 20 1 30 40 -1\n3 0 0 0 1 1 0 0 7 a name.png\n\n"
      << "4 1 0 0 0 0 0 0 7 c.png";
  std::ofstream(dir + "/points3D.txt") << "# p\n1 0.5 0.25 2 0 0 0 0.1 5 0 3 0 5 1\n";
  const Model m = ReadColmapModel(dir, "im");
  ASSERT_EQ(m.views.size(), 3u);
  EXPECT_EQ(m.views[0].name, "a name.png");
  EXPECT_EQ(m.views[1].name, "c.png");
  EXPECT_EQ(m.views[2].name, "b.png");
  EXPECT_EQ(m.views[0].path, "im/a name.png");
  EXPECT_DOUBLE_EQ(m.views[0].camera.fx(), 90);
  EXPECT_DOUBLE_EQ(m.views[0].camera.fy(), 90);
  EXPECT_DOUBLE_EQ(m.views[0].camera.cx(), 50);
  // Quaternion (0, 0, 0, 1) = 180 degrees about z.
  EXPECT_NEAR((m.views[0].camera.R - Eigen::Vector3d(-1, -1, 1).asDiagonal().toDenseMatrix()).norm(), 0, 1e-15);
  ASSERT_EQ(m.points.size(), 1u);
  EXPECT_EQ(m.points[0].views, (std::vector<int>{0, 2}));  // image 5 twice, deduplicated
}

TEST(ColmapModel, ReadsSharedTemple) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "no shared data");
  const std::string root = data + "/middlebury_templeSparseRing";
  const Model m = ReadColmapModel(root + "/sparse", root + "/images");
  ASSERT_EQ(m.views.size(), 16u);
  EXPECT_EQ(m.points.size(), 1444u);
  EXPECT_EQ(m.views[0].name, "templeSR0001.png");
  EXPECT_DOUBLE_EQ(m.views[0].camera.fx(), 1520.4);
  EXPECT_DOUBLE_EQ(m.views[0].camera.fy(), 1525.9);
  EXPECT_EQ(m.views[0].camera.width, 640);
  // README: view 01's observed points have depths 0.436..0.586 m.
  double lo = 1e9, hi = 0;
  size_t observations = 0;
  for (const auto& p : m.points) {
    observations += p.views.size();
    for (int v : p.views) {
      if (v != 0) continue;
      const double z = m.views[0].camera.ToCamera(p.xyz).z();
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
  }
  EXPECT_NEAR(lo, 0.436, 0.0006);
  EXPECT_NEAR(hi, 0.586, 0.0006);
  // The file has 4857 track elements (README: mean track length 3.3636), of which 4 repeat
  // an image within the same track and are merged.
  EXPECT_EQ(observations, 4853u);
}

}  // namespace
}  // namespace sdmvs
