// MVSNet (cams/, pair.txt) and Middlebury (*_par.txt) readers on small files written here.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/middlebury.h"
#include "sdmvs/io/mvsnet.h"
#include "sdmvs/io/workspace.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

Eigen::Matrix3d Rotation(int i) {
  return Eigen::AngleAxisd(0.2 * i + 0.1, Eigen::Vector3d(0.3, 1, 0.2 * i).normalized()).toRotationMatrix();
}

void WriteImage(const std::string& path, int w, int h) {
  fs::create_directories(fs::path(path).parent_path());
  ASSERT_TRUE(cv::imwrite(path, cv::Mat(h, w, CV_8UC3, cv::Scalar(10, 20, 30))));
}

void WriteCam(const std::string& path, int i, const std::string& depth_line) {
  const Eigen::Matrix3d R = Rotation(i);
  std::ofstream out(path);
  out.precision(17);
  out << "extrinsic\n";
  for (int r = 0; r < 3; ++r) out << R(r, 0) << " " << R(r, 1) << " " << R(r, 2) << " " << 0.5 * i - r << "\n";
  out << "0 0 0 1\n\nintrinsic\n" << 100 + i << " 0 40.5\n0 " << 101 + i << " 30.25\n0 0 1\n\n" << depth_line << "\n";
}

// Three views 00000000..00000002 (jpg, png, jpg) of 80x60 with the given depth lines and pairs.
std::string MakeMvsnetScene(const std::string& pair_text) {
  const std::string root = test::TempDir();
  fs::create_directories(root + "/cams");
  WriteImage(root + "/images/00000000.jpg", 80, 60);
  WriteImage(root + "/images/00000001.png", 80, 60);
  WriteImage(root + "/images/00000002.jpg", 80, 60);
  WriteCam(root + "/cams/00000000_cam.txt", 0, "2.5 0.01 100 3.5");  // explicit max
  WriteCam(root + "/cams/00000001_cam.txt", 1, "2 0.5");             // num defaults to 192
  WriteCam(root + "/cams/00000002_cam.txt", 2, "1.5 0.25 5");       // max = 1.5 + 0.25*4
  std::ofstream(root + "/pair.txt") << pair_text;
  return root;
}

TEST(Mvsnet, ReadsCamsPairsAndImages) {
  const std::string root = MakeMvsnetScene(
      "3\n0\n2 2 0.75 1 1249.5\n1\n3 0 10 2 -1 1 5\n2\n2 0 0 1 0.001\n");
  const Model m = ReadMvsnetModel(root);
  ASSERT_EQ(m.views.size(), 3u);
  EXPECT_EQ(m.views[1].name, "00000001.png");
  EXPECT_EQ(m.views[1].path, root + "/images/00000001.png");
  for (int i = 0; i < 3; ++i) {
    const Camera& c = m.views[i].camera;
    EXPECT_EQ(c.width, 80);
    EXPECT_EQ(c.height, 60);
    EXPECT_LE((c.R - Rotation(i)).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(c.t, Eigen::Vector3d(0.5 * i, 0.5 * i - 1, 0.5 * i - 2));
    EXPECT_EQ(c.fx(), 100 + i);
    EXPECT_EQ(c.fy(), 101 + i);
    EXPECT_EQ(c.cx(), 40.5);
    EXPECT_EQ(c.cy(), 30.25);
  }
  ASSERT_EQ(m.depth_min.size(), 3u);
  EXPECT_EQ(m.depth_min[0], 2.5);
  EXPECT_EQ(m.depth_max[0], 3.5);
  EXPECT_DOUBLE_EQ(m.depth_max[1], 2 + 0.5 * 191);
  EXPECT_DOUBLE_EQ(m.depth_max[2], 1.5 + 0.25 * 4);
  // Best first by score; score <= 0 and self-references dropped; fractional scores kept.
  EXPECT_EQ(m.pairs[0], (std::vector<int>{1, 2}));
  EXPECT_EQ(m.pairs[1], (std::vector<int>{0}));
  EXPECT_EQ(m.pairs[2], (std::vector<int>{1}));

  // Through the workspace: detected as MVSNet, problems follow the pairs and cam ranges.
  const Workspace ws = LoadWorkspace(root, WorkspaceOptions());
  EXPECT_EQ(ws.format, "mvsnet");
  EXPECT_EQ(ws.problems[0].srcs, (std::vector<int>{1, 2}));
  EXPECT_EQ(ws.problems[2].srcs, (std::vector<int>{1}));
  EXPECT_EQ(ws.problems[0].depth_min, 2.5);
  EXPECT_EQ(ws.problems[0].depth_max, 3.5);
  EXPECT_EQ(ws.DepthMapPath(1, "photometric"), root + "/stereo/depth_maps/00000001.png.photometric.bin");
}

void ExpectError(const std::function<void()>& f, const std::vector<std::string>& fragments) {
  try {
    f();
    FAIL() << "no error; expected " << fragments[0];
  } catch (const Error& e) {
    for (const auto& fragment : fragments) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  }
}

TEST(Mvsnet, BadInputsNameTheFile) {
  // Unknown source id in pair.txt, line 3.
  std::string root = MakeMvsnetScene("3\n0\n1 7 1\n1\n0\n2\n0\n");
  ExpectError([&] { ReadMvsnetModel(root); }, {"pair.txt line 3", "7"});
  // Unknown reference id.
  root = MakeMvsnetScene("1\n9\n0\n");
  ExpectError([&] { ReadMvsnetModel(root); }, {"pair.txt line 2", "9"});
  // Truncated pair list.
  root = MakeMvsnetScene("3\n0\n2 1 1\n");
  ExpectError([&] { ReadMvsnetModel(root); }, {"pair.txt", "ends"});
  // Malformed score.
  root = MakeMvsnetScene("1\n0\n1 1 abc\n");
  ExpectError([&] { ReadMvsnetModel(root); }, {"pair.txt line 3", "abc"});
  // Malformed cam file: a bad extrinsic value.
  root = MakeMvsnetScene("0\n");
  std::ofstream(root + "/cams/00000001_cam.txt") << "extrinsic\n1 0 0 0\n0 1 x 0\n";
  ExpectError([&] { ReadMvsnetModel(root); }, {"00000001_cam.txt line 3", "'x'"});
  // Zero focal length.
  root = MakeMvsnetScene("0\n");
  std::ofstream(root + "/cams/00000001_cam.txt")
      << "extrinsic\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\nintrinsic\n0 0 40\n0 100 30\n0 0 1\n";
  ExpectError([&] { ReadMvsnetModel(root); }, {"00000001_cam.txt", "focal"});
  // Missing image.
  root = MakeMvsnetScene("0\n");
  fs::remove(root + "/images/00000002.jpg");
  ExpectError([&] { ReadMvsnetModel(root); }, {"cannot read image", "00000002"});
  // No depth in the cams and no sparse points: the workspace asks for --depth_min/--depth_max.
  root = MakeMvsnetScene("0\n");
  for (int i = 0; i < 3; ++i) WriteCam(root + "/cams/0000000" + std::to_string(i) + "_cam.txt", i, "");
  ExpectError([&] { LoadWorkspace(root, WorkspaceOptions()); }, {"--depth_min", "--depth_max"});
  WorkspaceOptions forced;
  forced.depth_min = 1;
  forced.depth_max = 4;
  EXPECT_EQ(LoadWorkspace(root, forced).problems[1].depth_max, 4);
}

TEST(Middlebury, ReadsParFile) {
  const std::string root = test::TempDir();
  WriteImage(root + "/images/a.png", 64, 48);
  WriteImage(root + "/images/b.png", 64, 48);
  {
    std::ofstream out(root + "/scene_par.txt");
    out.precision(17);
    out << "2\n";
    for (int i = 0; i < 2; ++i) {
      const Eigen::Matrix3d R = Rotation(i);
      out << (i ? "b.png" : "a.png") << " " << 200 + i << " 0 32.5 0 " << 201 + i << " 24.5 0 0 1";
      for (int r = 0; r < 3; ++r) out << " " << R(r, 0) << " " << R(r, 1) << " " << R(r, 2);
      out << " " << i << " 0.5 " << 2 - i << "\n";
    }
  }
  const Model m = ReadMiddleburyModel(root + "/scene_par.txt", root + "/images");
  ASSERT_EQ(m.views.size(), 2u);
  EXPECT_EQ(m.views[1].name, "b.png");
  EXPECT_EQ(m.views[1].camera.width, 64);
  EXPECT_EQ(m.views[1].camera.fx(), 201);
  EXPECT_EQ(m.views[1].camera.fy(), 202);
  EXPECT_EQ(m.views[1].camera.cx(), 32.5);
  EXPECT_LE((m.views[1].camera.R - Rotation(1)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(m.views[1].camera.t, Eigen::Vector3d(1, 0.5, 1));
  // Auto-detected as Middlebury by the workspace (no sparse/, no cams/).
  WorkspaceOptions options;
  options.depth_min = 0.5;
  options.depth_max = 5;
  const Workspace ws = LoadWorkspace(root, options);
  EXPECT_EQ(ws.format, "middlebury");
  EXPECT_EQ(ws.problems[0].srcs.size(), 1u);

  // Too few views listed, malformed number, missing image.
  std::ofstream(root + "/short_par.txt") << "3\na.png 1 0 0 0 1 0 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n";
  ExpectError([&] { ReadMiddleburyModel(root + "/short_par.txt", root + "/images"); }, {"short_par.txt", "ends"});
  std::ofstream(root + "/bad_par.txt") << "1\na.png 1 0 0 0 1 0 0 0 1 1 0 0 0 1 0 0 0 1 0 0 zero\n";
  ExpectError([&] { ReadMiddleburyModel(root + "/bad_par.txt", root + "/images"); }, {"bad_par.txt line 2", "zero"});
  std::ofstream(root + "/missing_par.txt") << "1\nc.png 1 0 0 0 1 0 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n";
  ExpectError([&] { ReadMiddleburyModel(root + "/missing_par.txt", root + "/images"); },
              {"cannot read image '" + root + "/images/c.png'"});
}

}  // namespace
}  // namespace sdmvs
