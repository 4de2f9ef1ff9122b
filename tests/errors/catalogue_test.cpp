// The error catalogue (README "Errors", docs/errors.md), provoked through the real sdmvs binary:
// every bad input must give exit code != 0, exactly one stderr line "error: ..." that names the
// file or option, and no partial file under a final name in the output folder (no truncated or
// zero-length file, no stray temporary file). The environment prints how many bad inputs were
// tried.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "child_process.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

int g_bad_inputs = 0;  // bad inputs tried by this executable (printed at the end)

class CountReport : public ::testing::Environment {
 public:
  void TearDown() override {
    if (g_bad_inputs > 0) {
      std::printf("error catalogue: %d bad inputs tried through the sdmvs binary\n", g_bad_inputs);
    }
  }
};
const auto* const g_report = ::testing::AddGlobalTestEnvironment(new CountReport);

struct Expect {
  std::vector<std::string> fragments;  // all must be in the message
  int exit_code = 1;                   // 1 runtime error, 2 usage error
  bool no_files = true;                // the output folder holds no file at all afterwards
  std::string bad_input;               // a broken input placed in the output folder (not scanned)
};

// Runs `sdmvs <args>` in `dir` and checks the error contract; `out` is the output folder.
void ExpectCliError(const std::string& dir, const std::vector<std::string>& args, const Expect& expect,
                    const std::string& out, const test::ChildOptions& options_in = {}) {
  ++g_bad_inputs;
  std::vector<std::string> argv = {test::BinaryPath("sdmvs")};
  argv.insert(argv.end(), args.begin(), args.end());
  test::ChildOptions options = options_in;
  if (options.cwd.empty()) options.cwd = dir;
  const test::ChildResult r = test::RunChild(argv, options, dir + "/child" + std::to_string(g_bad_inputs));
  std::string command;
  for (const std::string& a : args) command += " " + a;
  SCOPED_TRACE("sdmvs" + command);
  EXPECT_EQ(r.signal, 0) << "crashed: " << r.err;
  EXPECT_EQ(r.exit_code, expect.exit_code) << r.out << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "not one line: " << r.err;
  for (const std::string& fragment : expect.fragments) {
    EXPECT_NE(r.err.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << r.err;
  }
  const std::string out_dir = fs::path(out).is_absolute() ? out : dir + "/" + out;
  for (const std::string& problem : test::IncompleteFiles(out_dir)) {
    if (expect.bad_input.empty() || problem.find(expect.bad_input) == std::string::npos) ADD_FAILURE() << problem;
  }
  if (expect.no_files) {
    const std::vector<std::string> files = test::FilesUnder(out_dir);
    EXPECT_TRUE(files.empty()) << files.size() << " files, e.g. " << (files.empty() ? "" : files[0]);
  }
}

// ---- a small COLMAP workspace (load-time errors need no device) -----------------------------

// <dir>/<name>: images (noise, so that JPEG files are not tiny) and a text or binary model.
std::string MakeColmap(const std::string& dir, const std::string& name, bool binary,
                       const std::string& extension = ".png") {
  const std::string root = dir + "/" + name;
  fs::remove_all(root);
  const Model model = test::TinyModel(extension);
  fs::create_directories(root + "/images");
  for (const View& v : model.views) {
    cv::Mat image(24, 32, CV_8UC3);
    cv::randu(image, 0, 255);
    EXPECT_TRUE(cv::imwrite(root + "/images/" + v.name, image));
  }
  if (binary) WriteColmapModelBinary(model, root + "/sparse");
  else WriteColmapModelText(model, root + "/sparse");
  return root;
}

void Edit(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = test::ReadFileText(path);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << path;
  text.replace(at, from.size(), to);
  test::WriteFileText(path, text);
}

class ErrorCatalogue : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
    dir_ = test::TempDir();
  }
  // `sdmvs <subcommand_> <ws> --output_path out` with a fresh output folder. Every
  // subcommand loads the workspace the same way; `fuse` starts fastest (no OpenCL platform to
  // enumerate), so the long lists of model errors use it and the others use run or depth.
  void ExpectRunError(const std::string& ws, const Expect& expect,
                      const std::vector<std::string>& extra = {}) {
    fs::remove_all(dir_ + "/out");
    std::vector<std::string> args = {subcommand_, ws, "--output_path", "out", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    ExpectCliError(dir_, args, expect, "out");
  }
  std::string dir_;
  std::string subcommand_ = "run";
};

TEST_F(ErrorCatalogue, MissingUnreadableAndTruncatedImages) {
  std::string ws = MakeColmap(dir_, "missing", false);
  fs::remove(ws + "/images/v2.png");
  ExpectRunError(ws, {{"cannot read image '" + ws + "/images/v2.png': no such file"}});

  ws = MakeColmap(dir_, "garbage", false);
  test::WriteFileText(ws + "/images/v0.png", "this is not a PNG file");
  ExpectRunError(ws, {{"cannot read image '" + ws + "/images/v0.png'", "corrupt"}});

  ws = MakeColmap(dir_, "folder", false);
  fs::remove(ws + "/images/v1.png");
  fs::create_directories(ws + "/images/v1.png");
  ExpectRunError(ws, {{"cannot read image '" + ws + "/images/v1.png': it is a folder"}});

  ws = MakeColmap(dir_, "empty", false);
  test::WriteFileText(ws + "/images/v1.png", "");
  ExpectRunError(ws, {{"cannot read image '" + ws + "/images/v1.png': the file is empty"}});

  // Truncated PNG and JPEG: the header (and so the size check) is intact; the end is missing.
  for (const std::string extension : {".png", ".jpg"}) {
    ws = MakeColmap(dir_, "truncated" + extension, false, extension);
    const std::string path = ws + "/images/v1" + extension;
    const std::string bytes = test::ReadFileText(path);
    for (double keep : {0.5, 0.9}) {
      test::WriteFileText(path, bytes.substr(0, static_cast<size_t>(bytes.size() * keep)));
      ExpectRunError(ws, {{"cannot read image '" + path + "'", "truncated"}});
    }
  }

  if (::geteuid() != 0) {  // root reads everything
    ws = MakeColmap(dir_, "unreadable", false);
    fs::permissions(ws + "/images/v0.png", fs::perms::none);
    ExpectRunError(ws, {{"cannot read image '" + ws + "/images/v0.png'"}});
    fs::permissions(ws + "/images/v0.png", fs::perms::owner_all);
  }

  // --image_path pointing at a folder that is not there: one message for all images.
  ws = MakeColmap(dir_, "image_path", false);
  ExpectRunError(ws, {{"images folder '" + dir_ + "/nowhere' does not exist", "--image_path"}},
                 {"--image_path", dir_ + "/nowhere"});
}

TEST_F(ErrorCatalogue, FolderInsideTheWorkspaceOrWithoutImages) {
  const std::string hint = "give the workspace folder that contains images/ and sparse/";
  // The sparse model folder instead of the workspace: sparse/, and a mapper's sparse/0.
  std::string ws = MakeColmap(dir_, "inside", false);
  ExpectRunError(ws + "/sparse", {{"'" + ws + "/sparse' is a COLMAP sparse model folder, not a workspace: " +
                                   hint + " ('" + ws + "')"}});
  fs::create_directories(ws + "/model/0");
  for (const char* file : {"cameras.txt", "images.txt", "points3D.txt"}) {
    fs::copy_file(ws + "/sparse/" + file, ws + "/model/0/" + file);
  }
  ExpectRunError(ws + "/model/0", {{"'" + ws + "/model/0' is a COLMAP sparse model folder", hint}});
  ExpectRunError(ws + "/model", {{"'" + ws + "/model' is a COLMAP sparse model folder", hint}});
  // The images folder instead of the workspace.
  ExpectRunError(ws + "/images", {{"'" + ws + "/images' holds images but no model", hint + " ('" + ws + "')"}});

  // images/ absent, empty, or holding other files: said once, not per image.
  ws = MakeColmap(dir_, "no_images", false);
  fs::remove_all(ws + "/images");
  ExpectRunError(ws, {{"images folder '" + ws + "/images' does not exist: " + hint,
                       "the 3 images the model lists (e.g. 'v0.png')"}});
  fs::create_directories(ws + "/images");
  ExpectRunError(ws, {{"images folder '" + ws + "/images' is empty: copy the 3 images the model "
                       "lists (e.g. 'v0.png') there"}});
  test::WriteFileText(ws + "/images/other.png", "x");
  ExpectRunError(ws, {{"images folder '" + ws + "/images' holds none of the 3 images the model lists"}});
}

TEST_F(ErrorCatalogue, ImageSizeDiffersFromItsCamera) {
  const std::string ws = MakeColmap(dir_, "size", false);
  ASSERT_TRUE(cv::imwrite(ws + "/images/v1.png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3))));
  ExpectRunError(ws, {{"image '" + ws + "/images/v1.png' is 64x48 but its camera says 32x24"}});
}

TEST_F(ErrorCatalogue, TruncatedAndCorruptBinaryModel) {
  subcommand_ = "fuse";
  const std::string ws = MakeColmap(dir_, "bin", true);
  for (const char* file : {"cameras.bin", "images.bin", "points3D.bin"}) {
    const std::string path = ws + "/sparse/" + file;
    const std::string good = test::ReadFileText(path);
    // Empty, inside the first record, one byte short (tests/io tries every length).
    for (size_t length : {size_t(0), size_t(13), good.size() - 1}) {
      test::WriteFileText(path, good.substr(0, length));
      ExpectRunError(ws, {{path, "byte"}});
    }
    test::WriteFileText(path, good + std::string(3, '\0'));
    ExpectRunError(ws, {{path, "unexpected bytes"}});
    // A count field of 2^40 records: must not try to allocate them.
    std::string huge = good;
    const uint64_t count = uint64_t(1) << 40;
    std::memcpy(&huge[0], &count, 8);
    test::WriteFileText(path, huge);
    ExpectRunError(ws, {{path}});
    test::WriteFileText(path, good);
  }
  const std::string cameras = ws + "/sparse/cameras.bin";
  std::string bytes = test::ReadFileText(cameras);
  bytes[12] = 99;  // camera model id of the first camera
  test::WriteFileText(cameras, bytes);
  ExpectRunError(ws, {{"cameras.bin byte 8", "unknown camera model id 99"}});
  bytes[12] = 4;  // OPENCV: has distortion
  test::WriteFileText(cameras, bytes);
  ExpectRunError(ws, {{"cameras.bin byte 8", "OPENCV", "colmap image_undistorter"}});
  const double zero = 0;
  bytes[12] = 1;  // PINHOLE again, fx = 0
  std::memcpy(&bytes[8 + 24], &zero, 8);
  test::WriteFileText(cameras, bytes);
  ExpectRunError(ws, {{"cameras.bin byte 8", "focal"}});

  const std::string ws2 = MakeColmap(dir_, "bin2", true);
  const std::string points = ws2 + "/sparse/points3D.bin";
  bytes = test::ReadFileText(points);
  bytes[8 + 8 + 24 + 3 + 8 + 8] = 77;  // track image id of the first point
  test::WriteFileText(points, bytes);
  ExpectRunError(ws2, {{"points3D.bin byte 8", "image 77"}});
}

TEST_F(ErrorCatalogue, MalformedTextModelLines) {
  struct Case {
    const char* file;
    const char* from;
    const char* to;
    std::vector<std::string> fragments;
  };
  subcommand_ = "fuse";
  const std::vector<Case> cases = {
      {"cameras.txt", "1 PINHOLE 32 24 30 30 16 12", "1 PINHOLE 32 24 30 30 16", {"cameras.txt line 4", "needs 4 parameters"}},
      {"cameras.txt", "1 PINHOLE 32 24", "1 PINHOLE 32x 24", {"cameras.txt line 4", "'32x'"}},
      {"cameras.txt", "1 PINHOLE 32 24", "1 PINHOLE 0 24", {"cameras.txt line 4", "width"}},
      {"cameras.txt", "1 PINHOLE", "1 FISHEYE_WHATEVER", {"cameras.txt line 4", "unknown camera model"}},
      {"cameras.txt", "2 PINHOLE 32 24 30 30 16 12", "2 OPENCV 32 24 30 30 16 12 0.1 0 0 0", {"cameras.txt line 5", "OPENCV", "image_undistorter"}},
      {"cameras.txt", "\n2 PINHOLE", "\n1 PINHOLE", {"cameras.txt line 5", "camera id 1"}},
      {"images.txt", "\n1 ", "\n1 abc ", {"images.txt line 5", "'abc'"}},
      {"images.txt", "\n1 ", "\n1 0 0 0 0 0 0 0 1 z.png\n\n1 ", {"images.txt line 5", "quaternion"}},
      {"images.txt", " 2 v1.png", " 9 v1.png", {"images.txt line 7", "camera 9"}},
      {"points3D.txt", "128 128 128 0 1 0", "128 128 128 0 1", {"points3D.txt line 4"}},
      {"points3D.txt", "128 128 128 0 1 0", "300 128 128 0 1 0", {"points3D.txt line 4", "colour"}},
      {"points3D.txt", "\n1 -0.14999999999999999 ", "\n1 nan ", {"points3D.txt line 4", "non-finite"}},
      {"points3D.txt", "128 128 128 0 1 0", "128 128 128 0 42 0", {"points3D.txt line 4", "image 42"}},
  };
  for (const Case& c : cases) {
    const std::string ws = MakeColmap(dir_, "text", false);
    Edit(ws + "/sparse/" + c.file, c.from, c.to);
    ExpectRunError(ws, {c.fragments});
  }
  // A missing model file, then no model at all.
  std::string ws = MakeColmap(dir_, "text", false);
  fs::remove(ws + "/sparse/points3D.txt");
  ExpectRunError(ws, {{"points3D.bin", "points3D.txt"}});
  fs::remove_all(ws + "/sparse");
  ExpectRunError(ws, {{ws, "--input_format"}});
  ExpectRunError(dir_ + "/no_such_workspace", {{"no_such_workspace", "not a folder"}});
}

TEST_F(ErrorCatalogue, BadFocalLengths) {
  subcommand_ = "depth";
  for (const char* focal : {"0", "nan", "-30", "inf"}) {
    const std::string ws = MakeColmap(dir_, "focal", false);
    Edit(ws + "/sparse/cameras.txt", "3 PINHOLE 32 24 30 30", std::string("3 PINHOLE 32 24 30 ") + focal);
    ExpectRunError(ws, {{"cameras.txt line 6", "camera 3", "focal"}});
  }
}

TEST_F(ErrorCatalogue, DuplicateImageNames) {
  subcommand_ = "fuse";
  std::string ws = MakeColmap(dir_, "duplicate", false);
  Edit(ws + "/sparse/images.txt", " 3 v2.png", " 3 v0.png");
  ExpectRunError(ws, {{"images.txt line", "'v0.png'", "images 1 and 3"}});
  ws = MakeColmap(dir_, "duplicate_id", false);
  Edit(ws + "/sparse/images.txt", "\n2 ", "\n1 ");
  ExpectRunError(ws, {{"images.txt", "image id 1"}});
}

// ---- MVSNet: pair.txt naming views that have no cam file ------------------------------------

std::string MakeMvsnet(const std::string& dir, const std::string& pair_text) {
  const std::string root = dir + "/mvsnet";
  fs::remove_all(root);
  fs::create_directories(root + "/cams");
  fs::create_directories(root + "/images");
  for (int i = 0; i < 3; ++i) {
    const std::string id = "0000000" + std::to_string(i);
    EXPECT_TRUE(cv::imwrite(root + "/images/" + id + ".png", cv::Mat(30, 40, CV_8UC3, cv::Scalar(9, 9, 9))));
    std::ofstream cam(root + "/cams/" + id + "_cam.txt");
    cam << "extrinsic\n1 0 0 " << 0.3 * i << "\n0 1 0 0\n0 0 1 0\n0 0 0 1\n\n"
        << "intrinsic\n40 0 20\n0 40 15\n0 0 1\n\n2 0.01 100\n";
  }
  test::WriteFileText(root + "/pair.txt", pair_text);
  return root;
}

TEST_F(ErrorCatalogue, PairFileNamingUnknownViews) {
  subcommand_ = "fuse";
  ExpectRunError(MakeMvsnet(dir_, "3\n0\n2 1 10 7 5\n1\n1 0 10\n2\n1 0 10\n"),
                 {{"pair.txt line 3", "source view id 7", "cams/00000007_cam.txt"}});
  ExpectRunError(MakeMvsnet(dir_, "3\n0\n1 1 10\n9\n1 0 10\n2\n1 0 10\n"),
                 {{"pair.txt line 4", "reference view id 9"}});
  ExpectRunError(MakeMvsnet(dir_, "3\n0\n1 1 10\n1\n1 0 10\n"), {{"pair.txt"}});  // ends early
  ExpectRunError(MakeMvsnet(dir_, "3\n0\n1 1 ten\n1\n1 0 10\n2\n1 0 10\n"), {{"pair.txt line 3", "'ten'"}});
}

// ---- runtime errors on a tiny synthetic scene -----------------------------------------------

const std::vector<std::string> kFast = {"--PatchMatch.num_iterations", "1",
                                        "--PatchMatch.num_geom_passes", "0"};

std::vector<std::string> Args(std::vector<std::string> args, const std::vector<std::string>& more = kFast) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

TEST_F(ErrorCatalogue, MaskOfTheWrongSize) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  const std::string mask = ws + "/masks/view_01.png.png";
  ASSERT_TRUE(fs::exists(mask));
  ASSERT_TRUE(cv::imwrite(mask, cv::Mat(50, 50, CV_16UC1, cv::Scalar(3))));
  const std::vector<std::string> deformed = {"--PatchMatch.cost_patch", "deformed", "--segmentation", "sam"};
  // Checked before any view is computed: nothing is written.
  ExpectCliError(dir_, Args({"depth", ws, "--output_path", "out", "--quiet"}, Args(deformed)),
                 {{"mask '" + mask + "' is 50x50 but image 'view_01.png' is 64x48"}}, "out");
  const std::string bytes = test::ReadFileText(ws + "/masks/view_00.png.png");
  test::WriteFileText(mask, bytes.substr(0, bytes.size() / 2));
  ExpectCliError(dir_, Args({"depth", ws, "--output_path", "out2", "--quiet"}, Args(deformed)),
                 {{"cannot read mask '" + mask + "'", "truncated"}}, "out2");
  fs::remove(mask);
  ExpectCliError(dir_, Args({"depth", ws, "--output_path", "out3", "--quiet"}, Args(deformed)),
                 {{"--segmentation sam: no mask for image 'view_01.png'"}}, "out3");
}

TEST_F(ErrorCatalogue, UnwritableOutputFolder) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  // A regular file where a folder should be: fails for root as well.
  test::WriteFileText(dir_ + "/a_file", "x");
  ExpectCliError(dir_, Args({"run", ws, "--output_path", "a_file/out", "--quiet"}),
                 {{"cannot write to output folder 'a_file/out': Not a directory"}}, "a_file_is_no_folder");
  ExpectCliError(dir_, {"fuse", ws, "--output_path", "a_file/out", "--quiet"},
                 {{"a_file/out"}}, "a_file_is_no_folder");
  if (::geteuid() != 0) {
    fs::create_directories(dir_ + "/readonly");
    fs::permissions(dir_ + "/readonly", fs::perms::owner_read | fs::perms::owner_exec);
    ExpectCliError(dir_, Args({"run", ws, "--output_path", "readonly", "--quiet"}),
                   {{"cannot write to output folder 'readonly'", "Permission denied"}}, "readonly");
    fs::permissions(dir_ + "/readonly", fs::perms::owner_all);
  }
}

// Copies the scene's exact depth and normal maps in as geometric maps: `fuse` then runs without
// a device.
void InstallGroundTruthMaps(const std::string& ws, const std::string& out) {
  for (const auto& entry : fs::directory_iterator(ws + "/images")) {
    const std::string name = entry.path().filename().string();
    fs::create_directories(out + "/stereo/depth_maps");
    fs::create_directories(out + "/stereo/normal_maps");
    fs::copy_file(ws + "/gt/" + name + ".depth.bin", out + "/stereo/depth_maps/" + name + ".geometric.bin");
    fs::copy_file(ws + "/gt/" + name + ".normal.bin", out + "/stereo/normal_maps/" + name + ".geometric.bin");
  }
}

TEST_F(ErrorCatalogue, DiskFullDuringFusion) {
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  InstallGroundTruthMaps(ws, dir_ + "/out");
  const size_t map_files = test::FilesUnder(dir_ + "/out").size();
  test::ChildOptions small;
  small.max_file_bytes = 8192;  // per file: the cloud of ~9000 points needs far more
  ExpectCliError(dir_, {"fuse", ws, "--output_path", "out", "--quiet", "--Fusion.min_consistent", "1"},
                 {{"cannot write 'out/fused.ply", "File too large"}, 1, false}, "out", small);
  EXPECT_EQ(test::FilesUnder(dir_ + "/out").size(), map_files) << "only the input maps remain";
  // Corrupt input maps: a truncated depth map, then one of another size.
  const std::string depth = "out/stereo/depth_maps/view_01.png.geometric.bin";  // as sdmvs names it
  const std::string good = test::ReadFileText(dir_ + "/" + depth);
  test::WriteFileText(dir_ + "/" + depth, good.substr(0, good.size() - 7));
  ExpectCliError(dir_, {"fuse", ws, "--output_path", "out", "--quiet"},
                 {{"cannot read dense map '" + depth + "'", "bytes"}, 1, false, depth}, "out");
  fs::remove(dir_ + "/" + depth);
  ExpectCliError(dir_, {"fuse", ws, "--output_path", "out", "--quiet"},
                 {{"fusion: missing depth map " + depth, "sdmvs depth"}, 1, false}, "out");
}

TEST_F(ErrorCatalogue, DiskFullDuringTheDepthStage) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  // Warm the kernel caches (PoCL writes compiled kernels to disk, over any file-size limit).
  test::ChildOptions plain;
  plain.cwd = dir_;
  const test::ChildResult warm = test::RunChild(
      Args({test::BinaryPath("sdmvs"), "depth", ws, "--output_path", "warm", "--quiet", "--views", "0:1"}),
      plain, dir_ + "/warm");
  ASSERT_EQ(warm.exit_code, 0) << warm.err;
  // 64x48 maps: depth 12 KiB fits under 20000 bytes, the normal map (36 KiB) does not.
  test::ChildOptions small;
  small.max_file_bytes = 20000;
  ExpectCliError(dir_, Args({"run", ws, "--output_path", "out", "--quiet"}),
                 {{"cannot write 'out/stereo/normal_maps/view_00.png.photometric.bin'", "File too large"}, 1, false},
                 "out", small);
  // The depth map that was written is complete; the pass is not marked done, so a rerun
  // computes it again (and then completes).
  EXPECT_TRUE(IsValidDenseMap(dir_ + "/out/stereo/depth_maps/view_00.png.photometric.bin"));
  EXPECT_FALSE(fs::exists(dir_ + "/out/stereo/intermediate/view_00.png.pass0.bin"));
}

TEST_F(ErrorCatalogue, NoOpenClPlatform) {
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  fs::create_directories(dir_ + "/no_vendors");
  test::ChildOptions none;
  none.env["OCL_ICD_VENDORS"] = dir_ + "/no_vendors";
  for (const char* sub : {"run", "depth"}) {
    ExpectCliError(dir_, Args({sub, ws, "--output_path", "out", "--quiet"}),
                   {{"no OpenCL platform found", "pocl-opencl-icd", "OCL_ICD_VENDORS"}}, "out", none);
  }
  ExpectCliError(dir_, {"devices"}, {{"no OpenCL device found; install pocl-opencl-icd"}}, "out", none);
}

TEST_F(ErrorCatalogue, DeviceProblems) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  ExpectCliError(dir_, Args({"run", ws, "--output_path", "out", "--quiet", "--device", "9:9"}),
                 {{"--device 9:9: no such OpenCL device", "found 0:0"}}, "out");
  // A kernel that does not build: WINDOW_RADIUS redefined to an undeclared name.
  test::ChildOptions bad_define;
  bad_define.env["SDMVS_EXTRA_CL_OPTIONS"] = "-DWINDOW_RADIUS=oops_not_a_number";
  ExpectCliError(dir_, Args({"depth", ws, "--output_path", "out", "--quiet"}),
                 {{"building kernels common.cl", "-DWINDOW_RADIUS=oops_not_a_number", "failed on",
                   "oops_not_a_number", "full build log: "}},
                 "out", bad_define);
  // An allocation the device refuses although the estimate fitted (a device that reports more
  // memory than it has): the message names the buffer, the sizes and the knobs.
  test::ChildOptions small_device;
  small_device.env["SDMVS_DEBUG_DEVICE_MEMORY"] = "100K";
  ExpectCliError(dir_, Args({"depth", ws, "--output_path", "out", "--quiet"}),
                 {{"cannot allocate ", " MiB for ", " of view 0 on ", "MiB in use of 0.1 MiB",
                   "SDMVS_DEBUG_DEVICE_MEMORY=100K", "--max_image_size", "--max_src_images"}},
                 "out", small_device);
  // The estimate exceeds --max_device_memory: refused before anything is allocated.
  ExpectCliError(dir_, Args({"depth", ws, "--output_path", "out", "--quiet", "--max_device_memory", "64K"}),
                 {{"needs ", "--max_device_memory 64K allows 0.1 MiB", "--max_image_size", "fits",
                   "--max_src_images"}},
                 "out");
  ExpectCliError(dir_, Args({"depth", ws, "--max_device_memory", "lots"}),
                 {{"--max_device_memory 'lots': expected a byte count"}, 2}, "out");
  ExpectCliError(dir_, Args({"depth", ws, "--views", "5:9"}), {{"--views 5:9", "has 3 views"}, 2}, "out");
}

// ---- inputs at the edges: each gives a result or a one-line error ---------------------------

// The synthetic scene's model, edited by `edit`, written back as text.
void EditModel(const std::string& ws, const std::function<void(Model*)>& edit) {
  Model model = ReadColmapModel(ws + "/sparse", ws + "/images");
  edit(&model);
  fs::remove_all(ws + "/sparse");
  WriteColmapModelText(model, ws + "/sparse");
}

// `sdmvs run` with the fast schedule into `out`: exit 0, a cloud, and no partial file.
void ExpectRunResult(const std::string& dir, const std::string& ws, const std::string& out,
                     const std::vector<std::string>& extra = {}) {
  std::vector<std::string> argv = {test::BinaryPath("sdmvs"), "run", ws, "--output_path", out, "--quiet"};
  argv.insert(argv.end(), kFast.begin(), kFast.end());
  argv.insert(argv.end(), extra.begin(), extra.end());
  test::ChildOptions options;
  options.cwd = dir;
  const test::ChildResult r = test::RunChild(argv, options, out + ".log");
  EXPECT_EQ(r.signal, 0) << r.err;
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::exists(out + "/fused.ply")) << r.out << r.err;
  EXPECT_TRUE(fs::exists(out + "/sdmvs-report.json")) << r.out << r.err;
  for (const std::string& problem : test::IncompleteFiles(out)) ADD_FAILURE() << problem;
}

TEST_F(ErrorCatalogue, OneViewWorkspace) {
  subcommand_ = "fuse";
  const std::string ws = MakeColmap(dir_, "one_view", false);
  EditModel(ws, [](Model* model) {
    model->views.resize(1);
    for (SparsePoint& p : model->points) p.views = {0};
  });
  ExpectRunError(ws, {{"workspace '" + ws + "' has 1 view; multi-view stereo needs at least 2"}});
}

// A view that observes no sparse point takes its depth range from the points that project into
// its image; with no point in front of any view there is nothing to take it from.
TEST_F(ErrorCatalogue, ViewsWithoutSparsePoints) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  EditModel(ws, [](Model* model) {
    for (SparsePoint& p : model->points) p.views.erase(std::remove(p.views.begin(), p.views.end(), 1), p.views.end());
  });
  ExpectRunResult(dir_, ws, dir_ + "/out_some");
  EXPECT_TRUE(IsValidDenseMap(dir_ + "/out_some/stereo/depth_maps/view_01.png.photometric.bin"));
  EditModel(ws, [](Model* model) { model->points.clear(); });
  ExpectCliError(dir_, Args({"run", ws, "--output_path", "out_none", "--quiet"}),
                 {{"view 'view_00.png'", "has no sparse point in front of it", "--depth_min"}}, "out_none");
}

TEST_F(ErrorCatalogue, OnePixelImage) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  ASSERT_TRUE(cv::imwrite(ws + "/images/view_01.png", cv::Mat(1, 1, CV_8UC3, cv::Scalar(90, 90, 90))));
  EditModel(ws, [](Model* model) { model->views[1].camera = model->views[1].camera.Resized(1, 1); });
  ExpectRunResult(dir_, ws, dir_ + "/out");
}

TEST_F(ErrorCatalogue, ImagesOfDifferentSizes) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 4, 64, 48);
  cv::Mat image = cv::imread(ws + "/images/view_02.png");
  cv::resize(image, image, cv::Size(40, 30), 0, 0, cv::INTER_AREA);
  ASSERT_TRUE(cv::imwrite(ws + "/images/view_02.png", image));
  EditModel(ws, [](Model* model) { model->views[2].camera = model->views[2].camera.Resized(40, 30); });
  ExpectRunResult(dir_, ws, dir_ + "/out");
  ExpectRunResult(dir_, ws, dir_ + "/out_sdmvs", {"--method", "sdmvs"});
  EXPECT_TRUE(IsValidDenseMap(dir_ + "/out/stereo/depth_maps/view_02.png.photometric.bin", 40, 30, 1));
}

TEST_F(ErrorCatalogue, TwoHundredSmallViews) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  SynthOptions synth;
  synth.num_views = 200;
  synth.width = 64;
  synth.height = 48;
  synth.view_spacing = 0.6;  // 120 degrees of arc
  synth.supersample = 1;
  synth.gt_surface_points = 100;
  synth.num_sparse_points = 600;
  const std::string ws = dir_ + "/views200";
  WriteSyntheticScene(RenderSyntheticScene(synth), ws);
  ExpectRunResult(dir_, ws, dir_ + "/out", {"--max_src_images", "4"});
  EXPECT_TRUE(IsValidDenseMap(dir_ + "/out/stereo/depth_maps/view_199.png.photometric.bin", 64, 48, 1));
}

// 12000 x 9000 images with the default limits on a host that pretends to have 8 GiB: the run
// must stop before any work and name the --max_image_size that fits (a run that started would
// be killed by the out-of-memory killer hours later).
TEST_F(ErrorCatalogue, HugeImagesWithTheDefaultMemoryLimit) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = MakeColmap(dir_, "huge", false);
  const cv::Mat huge(9000, 12000, CV_8UC3, cv::Scalar(30, 60, 90));
  EditModel(ws, [&](Model* model) {
    for (View& v : model->views) {
      v.camera = v.camera.Resized(12000, 9000);
      ASSERT_TRUE(cv::imwrite(ws + "/images/" + v.name, huge));
    }
  });
  test::ChildOptions small_host;
  small_host.env["SDMVS_DEBUG_HOST_MEMORY"] = "8G";
  // The host check, or on a device with less memory than 8 GiB the device check before it:
  // either names the --max_image_size that fits.
  for (const char* sub : {"run", "depth"}) {
    ExpectCliError(dir_, {sub, ws, "--output_path", "out", "--quiet"},
                   {{" needs ", " memory", "lower --max_image_size (", " fits"}}, "out", small_host);
  }
}

TEST_F(ErrorCatalogue, BadFocalLengthsInMvsnetAndMiddleburyInputs) {
  subcommand_ = "fuse";
  for (const char* focal : {"nan", "0"}) {
    const std::string ws = MakeMvsnet(dir_, "3\n0\n1 1 10\n1\n1 0 10\n2\n1 0 10\n");
    Edit(ws + "/cams/00000001_cam.txt", "intrinsic\n40 0 20", std::string("intrinsic\n") + focal + " 0 20");
    ExpectRunError(ws, {{"cams/00000001_cam.txt", "focal length fx = " + std::string(focal), "finite and positive"}});

    const std::string mb = dir_ + "/middlebury";
    fs::remove_all(mb);
    fs::create_directories(mb);
    std::string par = "3\n";
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(cv::imwrite(mb + "/v" + std::to_string(i) + ".png", cv::Mat(30, 40, CV_8UC3, cv::Scalar(9, 9, 9))));
      par += "v" + std::to_string(i) + ".png " + (i == 1 ? std::string(focal) : "40") +
             " 0 20 0 40 15 0 0 1 1 0 0 0 1 0 0 0 1 " + std::to_string(-0.3 * i) + " 0 0\n";
    }
    test::WriteFileText(mb + "/scene_par.txt", par);
    ExpectRunError(mb, {{"scene_par.txt line 3 (v1.png)", "focal length fx = " + std::string(focal)}},
                   {"--depth_min", "1", "--depth_max", "10"});
  }
}

// A workspace on a read-only file system (a read-only bind mount in a mount namespace of its
// own): the outputs cannot go into it, and the message says to give --output_path; with one,
// the run works.
TEST_F(ErrorCatalogue, WorkspaceOnAReadOnlyFileSystem) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  // unshare -m needs root; -r maps this user to root in a user namespace of its own.
  const std::string unshare = ::geteuid() == 0 ? "unshare -m" : "unshare -rm";
  std::string probe;
  if (test::RunCommand(unshare + " sh -c 'mount --bind \"" + ws + "\" \"" + ws +
                           "\" && mount -o remount,bind,ro \"" + ws + "\" \"" + ws + "\"'",
                       &probe) != 0) {
    GTEST_SKIP() << "this kernel gives no mount namespace to make a read-only file system: " << probe;
  }
  const auto read_only = [&](const std::string& args) {
    return std::vector<std::string>{
        "/bin/sh", "-c",
        unshare + " sh -c 'mount --bind \"" + ws + "\" \"" + ws + "\" && mount -o remount,bind,ro \"" +
            ws + "\" \"" + ws + "\" && exec \"" + test::BinaryPath("sdmvs") + "\" run \"" + ws +
            "\" --quiet --PatchMatch.num_iterations 1 --PatchMatch.num_geom_passes 0 " + args + "'"};
  };
  ++g_bad_inputs;
  test::ChildOptions options;
  options.cwd = dir_;
  test::ChildResult r = test::RunChild(read_only(""), options, dir_ + "/readonly");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_EQ(r.err, "error: cannot write to output folder '" + ws +
                       "': Read-only file system; the outputs go into the workspace unless "
                       "--output_path names a writable folder\n");
  EXPECT_FALSE(fs::exists(ws + "/stereo"));
  r = test::RunChild(read_only("--output_path \"" + dir_ + "/out\""), options, dir_ + "/readonly_out");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::exists(dir_ + "/out/fused.ply")) << r.out << r.err;
}

// ---- the output folder's lock ------------------------------------------------------------------

// A second run into a folder that a live run holds stops with the holder's pid; after the
// holder is killed with SIGKILL, the next run takes its lock over.
TEST_F(ErrorCatalogue, SecondRunIntoALockedFolder) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string ws = test::WriteTinySyntheticScene(dir_, "synth", 3, 64, 48);
  test::ChildOptions options;
  options.cwd = dir_;
  // The scalar reference device takes seconds per sweep: with 100 sweeps per pass the holder
  // still holds the lock when the other runs try (it is killed then, so its length costs
  // nothing).
  const test::Child holder = test::StartChild(
      Args({test::BinaryPath("sdmvs"), "depth", ws, "--output_path", "out", "--quiet", "--device", "reference"},
           {"--PatchMatch.num_iterations", "100", "--PatchMatch.num_geom_passes", "0"}),
      options, dir_ + "/holder");
  const std::string lock = dir_ + "/out/.sdmvs.lock";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  int status = 0;
  while (test::ReadFileText(lock).find("started") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline && test::ChildRunning(holder, &status)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_NE(test::ReadFileText(lock).find("pid " + std::to_string(holder.pid)), std::string::npos)
      << test::ReadFileText(holder.err_path);
  for (const bool fuse : {false, true}) {
    // The holder's files being written are temporary ones: not this run's to judge.
    const std::vector<std::string> args = {fuse ? "fuse" : "run", ws, "--output_path", "out", "--quiet"};
    ExpectCliError(dir_, fuse ? args : Args(args),
                   {{"output folder 'out' is in use by sdmvs depth (pid " + std::to_string(holder.pid),
                     "--output_path"}, 1, false, ".tmp."},
                   "out");
  }
  ::kill(holder.pid, SIGKILL);
  const test::ChildResult killed = test::WaitChild(holder);
  EXPECT_EQ(killed.signal, SIGKILL);
  std::vector<std::string> argv = Args({test::BinaryPath("sdmvs"), "depth", ws, "--output_path", "out"});
  const test::ChildResult next = test::RunChild(argv, options, dir_ + "/next");
  EXPECT_EQ(next.exit_code, 0) << next.err;
  EXPECT_NE(next.out.find("lock: took over the lock left by sdmvs depth (pid " + std::to_string(holder.pid)),
            std::string::npos)
      << next.out;
  EXPECT_FALSE(fs::exists(lock)) << "released at the end";
}

}  // namespace
}  // namespace sdmvs
