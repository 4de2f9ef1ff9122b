// End to end on a synthetic scene (geometry side): the GT visible surface, split into an input
// cloud (with noise and 5 % box outliers) and a disjoint dense GT cloud; clean -> Poisson ->
// trim -> files -> RunCloudEval of the mesh against the GT at two tolerances.
#include <gtest/gtest.h>

#include <random>

#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/geometry/point_cleanup.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace sdmvs {
namespace {

TEST(SyntheticScene, CleanedPoissonMeshMatchesTheGtSurface) {
  SynthOptions synth;
  synth.num_views = 6;
  synth.width = 80;  // the images are not used; the GT samples do not depend on their size
  synth.height = 60;
  synth.supersample = 1;
  synth.gt_surface_points = 200000;
  const SynthScene scene = RenderSyntheticScene(synth);
  ASSERT_EQ(scene.surface_points.size(), 200000u);

  // Input: 15000 samples (spacing ~0.05 on the ~38 units^2 visible area), sigma 0.002 along
  // the normal, plus 5 % uniform outliers in the bounding box. GT: the other 185000 samples.
  constexpr size_t kInput = 15000;
  std::mt19937_64 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  PointCloud input;
  std::vector<Eigen::Vector3f> gt;
  for (size_t i = 0; i < scene.surface_points.size(); ++i) {
    if (i < kInput) {
      input.points.push_back(scene.surface_points[i] + noise(rng) * scene.surface_normals[i]);
      input.normals.push_back(scene.surface_normals[i]);
    } else {
      gt.push_back(scene.surface_points[i]);
    }
  }
  Eigen::Vector3f lo = input.points[0], hi = input.points[0];
  for (const auto& p : input.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (size_t i = 0; i < kInput / 20; ++i) {
    const Eigen::Vector3f t(uniform(rng), uniform(rng), uniform(rng));
    input.points.push_back(lo + t.cwiseProduct(hi - lo));
    input.normals.push_back(Eigen::Vector3f(0, 0, 1));
  }

  const std::string dir = test::TempDir();
  WritePly(dir + "/fused.ply", input);
  PointCloud gt_cloud;
  gt_cloud.points = gt;
  WritePly(dir + "/gt.ply", gt_cloud);

  CleanupOptions clean;
  clean.outlier_percent = 5;
  RunCleanup(dir + "/fused.ply", dir + "/cleaned.ply", clean);
  const MeshReport mesh = RunMeshing(dir + "/cleaned.ply", dir + "/mesh.ply", MeshOptions());
  EXPECT_LT(mesh.faces, mesh.faces_before_trim) << "Poisson closes the room; trimming opens it";

  // The GT samples are ~0.014 apart, so a point exactly on the surface is typically ~0.007
  // from the nearest one: tolerances well above that, 0.02 and 0.05.
  CloudEvalOptions eval;
  eval.tolerances = {0.02, 0.05};
  const CloudEvalResult raw = EvaluateCloud(input.points, gt, eval);
  const CloudEvalResult cleaned = RunCloudEval(dir + "/cleaned.ply", dir + "/gt.ply", eval, "");
  const CloudEvalResult meshed = RunCloudEval(dir + "/mesh.ply", dir + "/gt.ply", eval, dir + "/mesh_eval.json");
  // Measured: mesh 0.971 / 0.960 at 0.02, 0.997 / 0.992 at 0.05.
  EXPECT_GT(meshed.per_tolerance[0].accuracy, 0.93);
  EXPECT_GT(meshed.per_tolerance[0].completeness, 0.93);
  EXPECT_GT(meshed.per_tolerance[1].accuracy, 0.98);
  EXPECT_GT(meshed.per_tolerance[1].completeness, 0.98);
  // Cleanup removed the outliers: accuracy of the raw cloud is capped near 1 / 1.05.
  EXPECT_LT(raw.per_tolerance[1].accuracy, 0.96);
  EXPECT_GT(cleaned.per_tolerance[1].accuracy, 0.99);
  // A surface fills the gaps between samples: the mesh is more complete than its input.
  EXPECT_GT(meshed.per_tolerance[0].completeness, cleaned.per_tolerance[0].completeness + 0.3);
}

}  // namespace
}  // namespace sdmvs
