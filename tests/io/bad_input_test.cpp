// Every kind of bad input gives sdmvs::Error whose one-line message names the file (and line
// or byte offset) or the option, never a crash.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/workspace.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

std::string MakeWorkspace(bool binary = false) {
  const std::string root = test::TempDir();
  const Model model = test::TinyModel();
  fs::create_directories(root + "/images");
  for (const View& v : model.views) {
    EXPECT_TRUE(cv::imwrite(root + "/images/" + v.name, cv::Mat(24, 32, CV_8UC1, cv::Scalar(9))));
  }
  if (binary) WriteColmapModelBinary(model, root + "/sparse");
  else WriteColmapModelText(model, root + "/sparse");
  return root;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}
// Replaces the first occurrence of `from` in the file.
void Edit(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = ReadText(path);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  WriteText(path, text);
}

void ExpectError(const std::function<void()>& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << fragments[0] << "'";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << "multi-line message: " << what;
    for (const auto& fragment : fragments) {
      EXPECT_NE(what.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << what;
    }
  }
}

void ExpectLoadError(const std::string& root, const std::vector<std::string>& fragments,
                     const WorkspaceOptions& options = WorkspaceOptions()) {
  ExpectError([&] { LoadWorkspace(root, options); }, fragments);
}

TEST(BadInput, TheGoodWorkspaceLoads) {
  for (bool binary : {false, true}) {
    const Workspace ws = LoadWorkspace(MakeWorkspace(binary), WorkspaceOptions());
    EXPECT_EQ(ws.model.views.size(), 3u);
    EXPECT_EQ(ws.problems[1].srcs.size(), 2u);
  }
}

TEST(BadInput, TruncatedBinaryFilesAtEveryLength) {
  const std::string root = MakeWorkspace(true);
  for (const char* file : {"cameras.bin", "images.bin", "points3D.bin"}) {
    const std::string path = root + "/sparse/" + file;
    const std::string good = ReadText(path);
    // Every length within the first records and the last ones, a stride in between (each
    // length costs a file write, slow on a busy disk).
    for (size_t length = 0; length < good.size(); length += (length < 100 || length + 40 > good.size()) ? 1 : 7) {
      WriteText(path, good.substr(0, length));
      ExpectError([&] { ReadColmapModel(root + "/sparse", root + "/images"); }, {path, "byte"});
    }
    WriteText(path, good + std::string(3, '\0'));
    ExpectError([&] { ReadColmapModel(root + "/sparse", root + "/images"); }, {path, "unexpected bytes"});
    WriteText(path, good);
  }
  // Truncated images.bin through the workspace, with the word "truncated".
  const std::string images = root + "/sparse/images.bin";
  const std::string good = ReadText(images);
  WriteText(images, good.substr(0, good.size() / 2));
  ExpectLoadError(root, {"images.bin", "truncated"});
}

TEST(BadInput, NonPinholeCameras) {
  std::string root = MakeWorkspace();
  Edit(root + "/sparse/cameras.txt", "2 PINHOLE 32 24 30 30 16 12", "2 OPENCV 32 24 30 30 16 12 0.1 0 0 0");
  ExpectLoadError(root, {"cameras.txt line 5", "OPENCV", "colmap image_undistorter"});
  root = MakeWorkspace();
  Edit(root + "/sparse/cameras.txt", "1 PINHOLE 32 24 30 30 16 12", "1 SIMPLE_RADIAL 32 24 30 16 12 0.01");
  ExpectLoadError(root, {"cameras.txt line 4", "SIMPLE_RADIAL", "image_undistorter"});
  root = MakeWorkspace();
  Edit(root + "/sparse/cameras.txt", "1 PINHOLE", "1 FISHEYE_WHATEVER");
  ExpectLoadError(root, {"cameras.txt line 4", "unknown camera model"});
  // Binary: model id at byte 12 (after uint64 count and uint32 camera id).
  const char* names[] = {"SIMPLE_RADIAL", "RADIAL", "OPENCV", "OPENCV_FISHEYE", "FULL_OPENCV", "FOV",
                         "SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE", "THIN_PRISM_FISHEYE"};
  for (int id = 2; id <= 10; ++id) {
    root = MakeWorkspace(true);
    std::string bytes = ReadText(root + "/sparse/cameras.bin");
    bytes[12] = static_cast<char>(id);
    WriteText(root + "/sparse/cameras.bin", bytes);
    ExpectLoadError(root, {"cameras.bin byte 8", names[id - 2], "image_undistorter"});
  }
  std::string bytes = ReadText(root + "/sparse/cameras.bin");
  bytes[12] = 99;
  WriteText(root + "/sparse/cameras.bin", bytes);
  ExpectLoadError(root, {"cameras.bin byte 8", "unknown camera model id 99"});
}

TEST(BadInput, BadFocalLengths) {
  for (const char* focal : {"0", "nan", "-30", "inf"}) {
    const std::string root = MakeWorkspace();
    Edit(root + "/sparse/cameras.txt", "3 PINHOLE 32 24 30 30", std::string("3 PINHOLE 32 24 30 ") + focal);
    ExpectLoadError(root, {"cameras.txt line 6", "camera 3", "focal"});
  }
  const std::string root = MakeWorkspace(true);
  std::string bytes = ReadText(root + "/sparse/cameras.bin");
  const double zero = 0;
  std::memcpy(&bytes[8 + 24], &zero, 8);  // fx of the first camera
  WriteText(root + "/sparse/cameras.bin", bytes);
  ExpectLoadError(root, {"cameras.bin byte 8", "focal"});
}

TEST(BadInput, ImageProblems) {
  std::string root = MakeWorkspace();
  ASSERT_TRUE(cv::imwrite(root + "/images/v1.png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3))));
  ExpectLoadError(root, {"image '" + root + "/images/v1.png' is 64x48 but its camera says 32x24"});
  root = MakeWorkspace();
  fs::remove(root + "/images/v2.png");
  ExpectLoadError(root, {"cannot read image '" + root + "/images/v2.png'"});
  root = MakeWorkspace();
  WriteText(root + "/images/v0.png", "garbage, not a png");
  ExpectLoadError(root, {"cannot read image '" + root + "/images/v0.png'"});
  // --image_path overrides the folder: an empty folder means missing images.
  WorkspaceOptions options;
  options.image_path = root + "/nowhere";
  ExpectLoadError(MakeWorkspace(), {"images folder '", "/nowhere' does not exist"}, options);
}

TEST(BadInput, EmptyModelNeedsDepthRange) {
  const std::string root = MakeWorkspace();
  Model model = test::TinyModel();
  model.points.clear();
  WriteColmapModelText(model, root + "/sparse");
  ExpectLoadError(root, {"--depth_min", "--depth_max", "v0.png"});
  WorkspaceOptions options;
  options.depth_min = 1;
  ExpectLoadError(root, {"--depth_min", "--depth_max"}, options);  // one end is not enough
  options.depth_max = 9;
  const Workspace ws = LoadWorkspace(root, options);
  EXPECT_EQ(ws.problems[0].depth_min, 1);
  EXPECT_EQ(ws.problems[0].depth_max, 9);
  EXPECT_EQ(ws.problems[0].srcs.size(), 2u);  // nearest-centre fallback
}

TEST(BadInput, ModelInconsistencies) {
  // Duplicate image names.
  std::string root = MakeWorkspace();
  Edit(root + "/sparse/images.txt", " 3 v2.png", " 3 v0.png");
  ExpectLoadError(root, {"images.txt line", "'v0.png'", "images 1 and 3"});
  // Unknown camera id.
  root = MakeWorkspace();
  Edit(root + "/sparse/images.txt", " 2 v1.png", " 9 v1.png");
  ExpectLoadError(root, {"images.txt line 7", "camera 9", "cameras.txt"});
  // A point refers to an image that does not exist.
  root = MakeWorkspace();
  Edit(root + "/sparse/points3D.txt", "128 128 128 0 1 0", "128 128 128 0 42 0");
  ExpectLoadError(root, {"points3D.txt line 4", "image 42", "images.txt"});
  // Duplicate ids.
  root = MakeWorkspace();
  Edit(root + "/sparse/cameras.txt", "\n2 PINHOLE", "\n1 PINHOLE");
  ExpectLoadError(root, {"cameras.txt line 5", "camera id 1"});
  root = MakeWorkspace();
  Edit(root + "/sparse/images.txt", "\n2 ", "\n1 ");
  ExpectLoadError(root, {"images.txt", "image id 1"});
  // Binary: a point refers to a missing image (track image id of point 1 -> 77).
  root = MakeWorkspace(true);
  std::string bytes = ReadText(root + "/sparse/points3D.bin");
  bytes[8 + 8 + 24 + 3 + 8 + 8] = 77;
  WriteText(root + "/sparse/points3D.bin", bytes);
  ExpectLoadError(root, {"points3D.bin byte 8", "image 77"});
}

TEST(BadInput, MalformedTextLines) {
  struct Case {
    const char* file;
    const char* from;
    const char* to;
    std::vector<std::string> fragments;
  };
  const std::vector<Case> cases = {
      {"cameras.txt", "1 PINHOLE 32 24 30 30 16 12", "1 PINHOLE 32 24 30 30 16", {"cameras.txt line 4", "needs 4 parameters"}},
      {"cameras.txt", "1 PINHOLE 32 24", "1 PINHOLE 32x 24", {"cameras.txt line 4", "'32x'"}},
      {"cameras.txt", "1 PINHOLE 32 24", "1 PINHOLE 0 24", {"cameras.txt line 4", "width"}},
      {"cameras.txt", "1 PINHOLE 32 24 30 30 16 12", "1 PINHOLE", {"cameras.txt line 4"}},
      {"images.txt", "\n1 ", "\n1 abc ", {"images.txt line 5", "'abc'"}},
      {"images.txt", " 1 v0.png", "", {"images.txt line 5"}},
      {"images.txt", "\n1 ", "\n1 0 0 0 0 0 0 0 1 z.png\n\n1 ", {"images.txt line 5", "quaternion"}},
      {"points3D.txt", "128 128 128 0 1 0", "128 128 128 0 1", {"points3D.txt line 4"}},
      {"points3D.txt", "128 128 128 0 1 0", "300 128 128 0 1 0", {"points3D.txt line 4", "colour"}},
      {"points3D.txt", "\n1 -0.14999999999999999 ", "\n1 nan ", {"points3D.txt line 4", "non-finite"}},
      {"points3D.txt", "\n1 ", "\n-1 ", {"points3D.txt line 4", "point id"}},
  };
  for (const Case& c : cases) {
    const std::string root = MakeWorkspace();
    Edit(root + "/sparse/" + c.file, c.from, c.to);
    ExpectLoadError(root, c.fragments);
  }
  // A POINTS2D line whose length is not a multiple of 3.
  const std::string root = MakeWorkspace();
  std::string text = ReadText(root + "/sparse/images.txt");
  const size_t second = text.find('\n', text.find("v0.png")) + 1;
  text.insert(second, "1.5 ");
  WriteText(root + "/sparse/images.txt", text);
  ExpectLoadError(root, {"images.txt line 6", "triples"});
}

TEST(BadInput, MissingFilesAndFolders) {
  std::string root = MakeWorkspace();
  fs::remove(root + "/sparse/points3D.txt");
  ExpectLoadError(root, {"points3D.bin", "points3D.txt"});
  root = test::TempDir();
  ExpectLoadError(root, {root, "--input_format"});
  ExpectLoadError(root + "/absent", {"absent", "not a folder"});
  WorkspaceOptions options;
  options.input_format = "colmap";
  ExpectLoadError(root, {"no COLMAP model", "--sparse_path"}, options);
  options.input_format = "mvsnet";
  ExpectLoadError(root, {"cams"}, options);
  options.input_format = "middlebury";
  ExpectLoadError(root, {"_par.txt", "--sparse_path"}, options);
  options.input_format = "pmvs";
  ExpectLoadError(root, {"--input_format", "pmvs"}, options);
  // A single view is not enough for multi-view stereo.
  root = MakeWorkspace();
  Model one = test::TinyModel();
  one.views.resize(1);
  one.points.clear();
  WriteColmapModelText(one, root + "/sparse");
  ExpectLoadError(root, {"at least 2"});
}

}  // namespace
}  // namespace sdmvs
