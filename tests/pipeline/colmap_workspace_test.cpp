// An sdmvs output folder is a COLMAP dense workspace: the files sdmvs writes beside its maps
// (stereo/fusion.cfg, patch-match.cfg, sparse/, images/) are checked directly, and, where the
// `colmap` program is installed (Debian: apt-get install colmap; CI installs it), COLMAP's own
// stereo_fusion and poisson_mesher run on the folder as it is. COLMAP's fused cloud is then
// compared with sdmvs's: both come from the same depth maps, so they must lie on the same
// surface (the ground truth) and name the same images for each point.
//
// The input model lists its images in reverse id order, as COLMAP's own writers may: the image
// indices of fused.ply.vis must follow the model file's order (what COLMAP reads), not sdmvs's
// view order, and the maps are at --max_image_size below the images' size, which COLMAP
// scales its cameras for.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "geometry/point_kd_tree.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> lines;
  std::istringstream in(test::ReadFileText(path));
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Rewrites images.txt with its images (two lines each) in reverse order.
void ReverseImageOrder(const std::string& images_txt) {
  std::vector<std::string> header, records;
  for (const std::string& line : Lines(images_txt)) {
    (line.rfind("#", 0) == 0 ? header : records).push_back(line);
  }
  ASSERT_EQ(records.size() % 2, 0u);
  std::ofstream out(images_txt, std::ios::binary | std::ios::trunc);
  for (const std::string& line : header) out << line << "\n";
  for (size_t i = records.size(); i >= 2; i -= 2) {
    out << records[i - 2] << "\n" << records[i - 1] << "\n";
  }
}

bool ColmapInstalled() {
  std::string output;
  return test::RunCommand("colmap help", &output) == 0 && output.find("COLMAP") != std::string::npos;
}

double Median(std::vector<double> values) {
  if (values.empty()) return NAN;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

// Median distance from each point of `cloud` to the nearest point of `to`.
double MedianDistance(const std::vector<Eigen::Vector3f>& cloud, const std::vector<Eigen::Vector3f>& to) {
  const geometry_internal::PointKdTree tree(to);
  std::vector<double> distances;
  for (const Eigen::Vector3f& p : cloud) {
    double squared = 0;
    tree.Nearest(p, &squared);
    distances.push_back(std::sqrt(squared));
  }
  return Median(distances);
}

// The scene and its sdmvs run, made once for all tests of this file.
struct SharedRun {
  std::string dir, out, log;
  int code = -1;
  PointCloud fused;
};

const SharedRun& RunOnce() {
  static const SharedRun run = [] {
    SharedRun r;
    r.dir = test::TempDir();
    SynthOptions synth;
    // Six views over 100 degrees: the extreme views see different parts of the scene, so that
    // a point's image list names a subset of the views (a permutation of the indices shows).
    synth.num_views = 6;
    synth.view_spacing = 20;
    synth.width = 160;
    synth.height = 120;
    synth.supersample = 1;
    synth.gt_surface_points = 40000;
    synth.num_sparse_points = 400;
    WriteSyntheticScene(RenderSyntheticScene(synth), r.dir + "/ws");
    ReverseImageOrder(r.dir + "/ws/sparse/images.txt");
    r.code = test::RunCommand(
        "cd '" + r.dir + "' && '" + test::BinaryPath("sdmvs") +
            "' run ws --output_path out --max_image_size 128 --PatchMatch.num_iterations 2"
            " --PatchMatch.num_geom_passes 1 --PatchMatch.num_geom_iterations 2 --clean false"
            " --mesh false --report false",
        &r.log);
    r.out = r.dir + "/out";
    if (r.code == 0) {
      r.fused = ReadPly(r.out + "/fused.ply");
      r.fused.visibility = ReadPlyVisibility(r.out + "/fused.ply.vis");
    }
    return r;
  }();
  return run;
}

// Median over the points of |z - z_gt| / z_gt, z the point's depth in the first image its
// visibility lists (an index into `model`'s images) and z_gt that image's GT depth there.
double MedianDepthError(const PointCloud& cloud, const Model& model, const std::string& gt_dir) {
  std::vector<DenseMap> gt;
  for (const View& view : model.views) gt.push_back(ReadDenseMap(gt_dir + "/" + view.name + ".depth.bin"));
  std::vector<double> errors;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (cloud.visibility[i].empty() || cloud.visibility[i][0] >= model.views.size()) continue;
    const uint32_t k = cloud.visibility[i][0];
    double z = 0;
    const Eigen::Vector2d uv = model.views[k].camera.Project(cloud.points[i].cast<double>(), &z);
    const int x = static_cast<int>(std::floor(uv.x())), y = static_cast<int>(std::floor(uv.y()));
    if (z <= 0 || x < 0 || y < 0 || x >= gt[k].width || y >= gt[k].height || !(gt[k].At(x, y) > 0)) {
      continue;
    }
    errors.push_back(std::abs(z - gt[k].At(x, y)) / gt[k].At(x, y));
  }
  return Median(errors);
}

class ColmapWorkspace : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
    SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
    const SharedRun& run = RunOnce();
    ASSERT_EQ(run.code, 0) << run.log;
    dir_ = run.dir;
    out_ = run.out;
    fused_ = run.fused;
    ASSERT_GT(fused_.points.size(), 2000u) << run.log;
  }
  std::string dir_, out_;
  PointCloud fused_;
};

TEST_F(ColmapWorkspace, OutputFolderHoldsWhatColmapReads) {
  // fusion.cfg: every view; patch-match.cfg: every view and its sources, by name.
  const std::vector<std::string> fusion_cfg = Lines(out_ + "/stereo/fusion.cfg");
  const std::vector<std::string> patch_match_cfg = Lines(out_ + "/stereo/patch-match.cfg");
  ASSERT_EQ(fusion_cfg.size(), 6u);
  ASSERT_EQ(patch_match_cfg.size(), 12u);
  for (int i = 0; i < 6; ++i) {
    const std::string name = "view_0" + std::to_string(i) + ".png";
    EXPECT_EQ(fusion_cfg[i], name);
    EXPECT_EQ(patch_match_cfg[2 * i], name);
    EXPECT_NE(patch_match_cfg[2 * i + 1].find(".png"), std::string::npos);
    EXPECT_EQ(patch_match_cfg[2 * i + 1].find(name), std::string::npos) << "a view is its own source";
    EXPECT_TRUE(fs::exists(out_ + "/stereo/depth_maps/" + name + ".geometric.bin"));
    EXPECT_TRUE(fs::exists(out_ + "/stereo/normal_maps/" + name + ".geometric.bin"));
  }
  // images/ is a link to the input's images; sparse/ the model at the images' resolution,
  // its images in the input file's order (view_05 first).
  ASSERT_TRUE(fs::is_symlink(out_ + "/images"));
  EXPECT_TRUE(fs::equivalent(out_ + "/images", dir_ + "/ws/images"));
  EXPECT_TRUE(fs::is_regular_file(out_ + "/images/view_02.png"));
  const Model written = ReadColmapModel(out_ + "/sparse", out_ + "/images");
  ASSERT_EQ(written.views.size(), 6u);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(written.views[k].name, "view_0" + std::to_string(5 - k) + ".png");
    EXPECT_EQ(written.views[k].camera.width, 160);
    EXPECT_EQ(written.views[k].camera.height, 120);
  }
  EXPECT_EQ(written.points.size(), 400u);
}

TEST_F(ColmapWorkspace, VisibilityIndicesNameTheModelFilesImages) {
  // Image k of the written model (its file order) must see point p where fused.ply.vis lists
  // k for p: p projects into it, onto a pixel whose depth agrees within 2 %.
  const Model written = ReadColmapModel(out_ + "/sparse", out_ + "/images");
  std::vector<DenseMap> depth(written.views.size());
  std::vector<Camera> cameras;
  for (const View& view : written.views) {
    depth[cameras.size()] = ReadDenseMap(out_ + "/stereo/depth_maps/" + view.name + ".geometric.bin");
    cameras.push_back(view.camera.Resized(depth[cameras.size()].width, depth[cameras.size()].height));
  }
  size_t listed = 0, agreeing = 0;
  for (size_t i = 0; i < fused_.points.size(); ++i) {
    for (uint32_t k : fused_.visibility[i]) {
      ASSERT_LT(k, written.views.size());
      ++listed;
      double z = 0;
      const Eigen::Vector2d uv = cameras[k].Project(fused_.points[i].cast<double>(), &z);
      const int x = static_cast<int>(std::floor(uv.x())), y = static_cast<int>(std::floor(uv.y()));
      if (z <= 0 || x < 0 || y < 0 || x >= depth[k].width || y >= depth[k].height) continue;
      const float d = depth[k].At(x, y);
      agreeing += d > 0 && std::abs(d - z) < 0.02 * z;
    }
  }
  EXPECT_GT(static_cast<double>(agreeing) / listed, 0.95) << agreeing << " of " << listed;
  // The first image listed is the point's reference view. Fusion takes the references in
  // sdmvs's view order, and the first one (view_00) consumes the most pixels: the image most
  // often listed first must be view_00, the model file's last.
  std::vector<size_t> first(written.views.size(), 0);
  for (const std::vector<uint32_t>& views : fused_.visibility) ++first[views[0]];
  const size_t most = std::max_element(first.begin(), first.end()) - first.begin();
  EXPECT_EQ(written.views[most].name, "view_00.png") << "image " << most << " is listed first most often";
}

TEST_F(ColmapWorkspace, ColmapStereoFusionAndPoissonMesherReadIt) {
  SDMVS_SKIP_IF_MISSING(!ColmapInstalled(), "colmap is not installed (apt-get install colmap)");
  // COLMAP's fusion with a rule close to sdmvs's: a point needs 3 pixels (sdmvs: the reference
  // and 2 agreeing sources), the same reprojection, depth and normal limits (its defaults).
  std::string output;
  int code = test::RunCommand("cd '" + dir_ + "' && colmap stereo_fusion --workspace_path out"
                              " --input_type geometric --output_path out/colmap_fused.ply"
                              " --StereoFusion.min_num_pixels 3",
                              &output);
  ASSERT_EQ(code, 0) << output;
  PointCloud colmap = ReadPly(out_ + "/colmap_fused.ply");
  colmap.visibility = ReadPlyVisibility(out_ + "/colmap_fused.ply.vis");
  ASSERT_EQ(colmap.visibility.size(), colmap.points.size());

  // Both clouds on the ground-truth surface: each point's depth in the first image its
  // visibility lists against that image's GT depth (full size). COLMAP's fusion puts a pixel's
  // point on the ray through its corner (sdmvs: its centre), half a pixel off, which shows on
  // slanted surfaces.
  const Model written = ReadColmapModel(out_ + "/sparse", out_ + "/images");
  const double ours_error = MedianDepthError(fused_, written, dir_ + "/ws/gt");
  const double colmap_error = MedianDepthError(colmap, written, dir_ + "/ws/gt");
  const double colmap_to_ours = MedianDistance(colmap.points, fused_.points);
  std::printf("colmap stereo_fusion: %zu points (sdmvs: %zu); median relative depth error against "
              "GT %.4f (sdmvs %.4f); median distance to the nearest sdmvs point %.4f (a pixel is "
              "0.03 units here)\n",
              colmap.points.size(), fused_.points.size(), colmap_error, ours_error, colmap_to_ours);
  EXPECT_GT(colmap.points.size(), fused_.points.size() / 3);
  EXPECT_LT(colmap.points.size(), fused_.points.size() * 3);
  EXPECT_LT(ours_error, 0.005);
  EXPECT_LT(colmap_error, 0.01);
  EXPECT_LT(colmap_to_ours, 0.03);

  // For points both fusions made at the same place (within a pixel), the images each lists
  // mostly agree (the same index space: the model file's image order).
  const geometry_internal::PointKdTree tree(fused_.points);
  std::vector<double> overlaps;
  for (size_t i = 0; i < colmap.points.size(); ++i) {
    double squared = 0;
    const uint32_t j = tree.Nearest(colmap.points[i], &squared);
    if (squared > 0.03 * 0.03) continue;
    const std::set<uint32_t> a(colmap.visibility[i].begin(), colmap.visibility[i].end());
    const std::set<uint32_t> b(fused_.visibility[j].begin(), fused_.visibility[j].end());
    size_t common = 0;
    for (uint32_t k : a) common += b.count(k);
    overlaps.push_back(static_cast<double>(common) / (a.size() + b.size() - common));
  }
  ASSERT_GT(overlaps.size(), colmap.points.size() / 2);
  std::printf("colmap stereo_fusion: %zu of its points within a pixel of an sdmvs point; median "
              "Jaccard overlap of their image lists %.2f\n",
              overlaps.size(), Median(overlaps));
  EXPECT_GE(Median(overlaps), 0.65);  // 0.75 measured; 0.50 with the indices in view order

  // Depth 9 and trim 4: the density values of a cloud this small (2..8) stay below COLMAP's
  // default trim of 10, which would cut every face.
  code = test::RunCommand("cd '" + dir_ + "' && colmap poisson_mesher --input_path out/fused.ply"
                          " --output_path out/colmap_poisson.ply --PoissonMeshing.depth 9"
                          " --PoissonMeshing.trim 4",
                          &output);
  ASSERT_EQ(code, 0) << output;
  const std::string mesh = test::ReadFileText(out_ + "/colmap_poisson.ply");
  const size_t faces = mesh.find("element face ");
  ASSERT_NE(faces, std::string::npos) << mesh.substr(0, 400);
  EXPECT_GT(std::stol(mesh.substr(faces + 13)), 100) << mesh.substr(0, 400);

  // delaunay_mesher reads sparse/, fused.ply and fused.ply.vis; Debian's COLMAP is built
  // without CGAL, which it needs.
  code = test::RunCommand("cd '" + dir_ + "' && colmap delaunay_mesher --input_path out"
                          " --input_type dense --output_path out/colmap_delaunay.ply",
                          &output);
  if (output.find("requires CGAL") != std::string::npos) {
    std::printf("colmap delaunay_mesher: this COLMAP is built without CGAL; not run\n");
  } else {
    ASSERT_EQ(code, 0) << output;
    EXPECT_NE(test::ReadFileText(out_ + "/colmap_delaunay.ply").find("element face "), std::string::npos);
  }
}

}  // namespace
}  // namespace sdmvs
