// Synthetic scenes: the ground truth is checked against independent computations (camera
// maths written out here, analytic planes, cross-view warps), not against the renderer's own
// helpers.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "sdmvs/core/error.h"
#include "sdmvs/synth/synthetic_scene.h"

namespace sdmvs {
namespace {

SynthOptions SmallOptions() {
  SynthOptions o;
  o.width = 200;
  o.height = 150;
  o.num_views = 8;
  o.gt_surface_points = 20000;
  o.num_sparse_points = 300;
  return o;
}

const SynthScene& TexturedScene() {
  static const SynthScene scene = RenderSyntheticScene(SmallOptions());
  return scene;
}

int LabelId(const SynthScene& scene, const std::string& name) {
  for (size_t i = 0; i < scene.label_names.size(); ++i) {
    if (scene.label_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

// Ray direction in the world for continuous pixel coordinates, scaled to camera z = 1.
Eigen::Vector3d WorldRay(const Camera& c, double x, double y) {
  return c.R.transpose() * (c.K.inverse() * Eigen::Vector3d(x, y, 1.0));
}

Eigen::Vector3d CentreOf(const Camera& c) { return -c.R.transpose() * c.t; }

// World point of pixel (u, v) at its GT depth.
Eigen::Vector3d Backproject(const SynthView& view, int u, int v) {
  const double z = view.depth.At(u, v);
  return CentreOf(view.camera) + z * WorldRay(view.camera, u + 0.5, v + 0.5);
}

// Continuous image coordinates and camera-z depth of a world point.
Eigen::Vector2d ProjectPoint(const Camera& c, const Eigen::Vector3d& X, double* depth) {
  const Eigen::Vector3d p = c.K * (c.R * X + c.t);
  *depth = p.z();
  return Eigen::Vector2d(p.x() / p.z(), p.y() / p.z());
}

uint16_t LabelAt(const SynthView& v, int x, int y) {
  return v.labels[static_cast<size_t>(y) * v.camera.width + x];
}

double GrayAt(const SynthView& v, int x, int y) {
  const uint8_t* p = &v.rgb[3 * (static_cast<size_t>(y) * v.camera.width + x)];
  return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

// The four pixels around continuous coordinate (x, y) (centres at +0.5) when all exist and
// carry `label`; their bilinear weights in *w.
bool BilinearCell(const SynthView& v, const Eigen::Vector2d& xy, uint16_t label, int* x0,
                  int* y0, double* wx, double* wy) {
  const double fx = xy.x() - 0.5, fy = xy.y() - 0.5;
  *x0 = static_cast<int>(std::floor(fx));
  *y0 = static_cast<int>(std::floor(fy));
  if (*x0 < 0 || *y0 < 0 || *x0 + 1 >= v.camera.width || *y0 + 1 >= v.camera.height) return false;
  for (int dy = 0; dy < 2; ++dy) {
    for (int dx = 0; dx < 2; ++dx) {
      if (LabelAt(v, *x0 + dx, *y0 + dy) != label) return false;
    }
  }
  *wx = fx - *x0;
  *wy = fy - *y0;
  return true;
}

// Depth at a continuous position by bilinear interpolation of inverse depth (exact on
// planes, whose inverse depth is affine in the image); 0 when the cell leaves `label`.
double InterpolatedDepth(const SynthView& v, const Eigen::Vector2d& xy, uint16_t label) {
  int x0, y0;
  double wx, wy;
  if (!BilinearCell(v, xy, label, &x0, &y0, &wx, &wy)) return 0;
  auto inv = [&](int x, int y) { return 1.0 / v.depth.At(x, y); };
  const double i = (1 - wy) * ((1 - wx) * inv(x0, y0) + wx * inv(x0 + 1, y0)) +
                   wy * ((1 - wx) * inv(x0, y0 + 1) + wx * inv(x0 + 1, y0 + 1));
  return 1.0 / i;
}

double InterpolatedGray(const SynthView& v, int x0, int y0, double wx, double wy) {
  return (1 - wy) * ((1 - wx) * GrayAt(v, x0, y0) + wx * GrayAt(v, x0 + 1, y0)) +
         wy * ((1 - wx) * GrayAt(v, x0, y0 + 1) + wx * GrayAt(v, x0 + 1, y0 + 1));
}

// Max - min gray over the 3 x 3 neighbourhood: large at blob edges and fine detail, where
// resampling a view at another footprint legitimately changes the colour.
double LocalGrayRange(const SynthView& v, int x, int y) {
  double lo = 255, hi = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      lo = std::min(lo, GrayAt(v, x + dx, y + dy));
      hi = std::max(hi, GrayAt(v, x + dx, y + dy));
    }
  }
  return hi - lo;
}

bool InteriorPixel(const SynthView& v, int x, int y) {
  if (x < 1 || y < 1 || x + 1 >= v.camera.width || y + 1 >= v.camera.height) return false;
  const uint16_t l = LabelAt(v, x, y);
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (LabelAt(v, x + dx, y + dy) != l) return false;
    }
  }
  return true;
}

double Percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return values[static_cast<size_t>(q * (values.size() - 1))];
}

TEST(SynthScene, EveryPixelHitsASurface) {
  for (const int views : {5, 12}) {
    for (const bool portrait : {false, true}) {
      SynthOptions o;
      o.num_views = views;
      o.view_spacing = 120.0 / (views - 1);  // the widest arc allowed
      o.width = portrait ? 48 : 64;
      o.height = portrait ? 64 : 48;
      o.supersample = 1;
      o.gt_surface_points = 100;
      o.num_sparse_points = 10;
      const SynthScene scene = RenderSyntheticScene(o);
      ASSERT_EQ(static_cast<int>(scene.views.size()), views);
      for (const SynthView& v : scene.views) {
        for (size_t i = 0; i < v.labels.size(); ++i) {
          ASSERT_NE(v.labels[i], 0) << v.name << " pixel " << i;
          ASSERT_GT(v.depth.data[i], 0.0f) << v.name << " pixel " << i;
        }
      }
    }
  }
}

TEST(SynthScene, SkyBackdropOpensTheRoomAboveTheWalls) {
  SynthOptions o = SmallOptions();
  o.backdrop = "sky";
  o.supersample = 1;
  const SynthScene scene = RenderSyntheticScene(o);
  for (const std::string& name : scene.label_names) EXPECT_NE(name, "ceiling");
  for (const SynthView& v : scene.views) {
    const int w = v.camera.width, h = v.camera.height;
    size_t sky = 0;
    for (int x = 0; x < w; ++x) {
      // In every column the sky is a run from the top row down to the walls' top edge: above a
      // surface pixel there is never sky below it.
      bool surface_seen = false;
      for (int y = 0; y < h; ++y) {
        const size_t i = static_cast<size_t>(y) * w + x;
        const bool is_sky = v.labels[i] == 0;
        ASSERT_EQ(is_sky, !(v.depth.data[i] > 0)) << v.name << " " << x << "," << y;
        if (is_sky) {
          ASSERT_FALSE(surface_seen) << v.name << " sky below a surface at " << x << "," << y;
          ++sky;
          // Bright and bluish white.
          const uint8_t* rgb = &v.rgb[3 * i];
          EXPECT_GE(rgb[2], 230) << v.name;
          EXPECT_GE(rgb[2], rgb[0]) << v.name;
        } else {
          surface_seen = true;
        }
      }
    }
    // The walls' top edge crosses every view: some sky, most of the image scene.
    EXPECT_GT(sky, static_cast<size_t>(w) * h / 20) << v.name;
    EXPECT_LT(sky, static_cast<size_t>(w) * h / 2) << v.name;
  }
  // Sparse points and GT samples lie on surfaces, none in the sky.
  for (const SparsePoint& p : scene.model.points) {
    EXPECT_LE(p.xyz.z(), 1.2 + 1e-9);
  }
  for (const Eigen::Vector3f& p : scene.surface_points) EXPECT_LE(p.z(), 1.2f + 1e-5f);
}

TEST(SynthScene, PlaneDepthIsTheAnalyticRayPlaneIntersection) {
  const SynthScene& scene = TexturedScene();
  // The floor is z = 0 and the back wall y = -1.6 (synthetic_scene.h). Floor depth alone is
  // constant along image rows (the cameras have no roll); the wall also pins x.
  struct PlaneCase {
    const char* name;
    int axis;
    double offset;
  };
  for (const PlaneCase plane : {PlaneCase{"floor", 2, 0.0}, PlaneCase{"wall.back", 1, -1.6}}) {
    const int label = LabelId(scene, plane.name);
    ASSERT_GT(label, 0) << plane.name;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    normal[plane.axis] = 1;
    int checked = 0;
    for (const SynthView& v : scene.views) {
      const Eigen::Vector3d C = CentreOf(v.camera);
      for (int y = 0; y < v.camera.height; ++y) {
        for (int x = 0; x < v.camera.width; ++x) {
          if (LabelAt(v, x, y) != label) continue;
          // C + depth * ray on the plane, with the ray scaled to camera z = 1.
          const double expected =
              (plane.offset - C[plane.axis]) / WorldRay(v.camera, x + 0.5, y + 0.5)[plane.axis];
          ASSERT_NEAR(v.depth.At(x, y), expected, 1e-5 * expected)
              << plane.name << " " << v.name << " " << x << "," << y;
          // Its normal is the plane's, seen from the camera (the room's inside).
          const Eigen::Vector3d n(v.normal.At(x, y, 0), v.normal.At(x, y, 1),
                                  v.normal.At(x, y, 2));
          ASSERT_NEAR((v.camera.R.transpose() * n - normal).norm(), 0, 1e-6) << plane.name;
          ++checked;
        }
      }
    }
    EXPECT_GT(checked, 8 * 200 * 150 / 10) << plane.name;  // a good part of every view
  }
}

TEST(SynthScene, ViewsArePhotoAndNormalConsistent) {
  const SynthScene& scene = TexturedScene();
  const int sphere = LabelId(scene, "sphere");
  std::vector<double> gray_errors, smooth_gray_errors;
  std::vector<double> plane_normal_errors_deg, sphere_normal_errors_deg;
  uint64_t state = 12345;
  auto next = [&state](int n) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<int>((state >> 33) % static_cast<uint64_t>(n));
  };
  const int n = static_cast<int>(scene.views.size());
  for (int sample = 0; sample < 6000; ++sample) {
    const int i = next(n);
    const int j = std::clamp(i + (next(2) ? 1 : -1) * (1 + next(2)), 0, n - 1);
    if (i == j) continue;
    const SynthView& vi = scene.views[i];
    const SynthView& vj = scene.views[j];
    const int x = next(vi.camera.width), y = next(vi.camera.height);
    if (!InteriorPixel(vi, x, y)) continue;
    const uint16_t label = LabelAt(vi, x, y);
    const Eigen::Vector3d X = Backproject(vi, x, y);
    double depth_j;
    const Eigen::Vector2d xy = ProjectPoint(vj.camera, X, &depth_j);
    int x0, y0;
    double wx, wy;
    if (depth_j <= 0 || !BilinearCell(vj, xy, label, &x0, &y0, &wx, &wy)) continue;
    const double gt_j = InterpolatedDepth(vj, xy, label);
    if (std::abs(gt_j - depth_j) > 1e-3 * depth_j) continue;  // occluded in view j
    const double gray_error = std::abs(GrayAt(vi, x, y) - InterpolatedGray(vj, x0, y0, wx, wy));
    gray_errors.push_back(gray_error);
    if (LocalGrayRange(vi, x, y) <= 24) smooth_gray_errors.push_back(gray_error);
    const Eigen::Vector3d ni(vi.normal.At(x, y, 0), vi.normal.At(x, y, 1), vi.normal.At(x, y, 2));
    const Eigen::Vector3d expected = vj.camera.R * (vi.camera.R.transpose() * ni);
    Eigen::Vector3d nj = Eigen::Vector3d::Zero();
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        const double w = (dx ? wx : 1 - wx) * (dy ? wy : 1 - wy);
        for (int c = 0; c < 3; ++c) nj[c] += w * vj.normal.At(x0 + dx, y0 + dy, c);
      }
    }
    nj.normalize();
    // atan2 of cross and dot stays accurate near 0, where acos(dot) loses half the digits.
    const double angle = std::atan2(expected.cross(nj).norm(), expected.dot(nj)) * 180 / M_PI;
    (label == sphere ? sphere_normal_errors_deg : plane_normal_errors_deg).push_back(angle);
  }
  ASSERT_GT(gray_errors.size(), 2000u);
  std::printf("gray error median %.2f p90 %.2f p95 %.2f p99 %.2f max %.2f (n=%zu); smooth: p95 %.2f"
              " p99 %.2f max %.2f (n=%zu); plane normal max %.5f;"
              " sphere normal p95 %.3f max %.3f (n=%zu)\n",
              Percentile(gray_errors, 0.5), Percentile(gray_errors, 0.9), Percentile(gray_errors, 0.95),
              Percentile(gray_errors, 0.99), Percentile(gray_errors, 1.0), gray_errors.size(),
              Percentile(smooth_gray_errors, 0.95), Percentile(smooth_gray_errors, 0.99),
              Percentile(smooth_gray_errors, 1.0), smooth_gray_errors.size(),
              Percentile(plane_normal_errors_deg, 1.0), Percentile(sphere_normal_errors_deg, 0.95),
              Percentile(sphere_normal_errors_deg, 1.0), sphere_normal_errors_deg.size());
  // Colours: measured here median 0.67 gray levels over all pixels; where the 3 x 3
  // neighbourhood is smooth (no blob edge) p95 2.5, p99 4.0. Near sharp edges bilinear
  // resampling of the other view legitimately differs more. Shifting the warp by half a
  // pixel moves the smooth p95 to ~5.
  EXPECT_LT(Percentile(gray_errors, 0.5), 1.5);
  ASSERT_GT(smooth_gray_errors.size(), 1500u);
  EXPECT_LT(Percentile(smooth_gray_errors, 0.95), 3.5);
  EXPECT_LT(Percentile(smooth_gray_errors, 0.99), 5.0);
  // Normals: equal up to float rounding on planes; on the sphere the pixel containing the
  // projection has its centre up to 0.7 px away (1.5 degrees per pixel face-on, more
  // towards the silhouette).
  EXPECT_LT(Percentile(plane_normal_errors_deg, 1.0), 1e-3);
  ASSERT_GT(sphere_normal_errors_deg.size(), 50u);
  EXPECT_LT(Percentile(sphere_normal_errors_deg, 0.95), 2.0);
  EXPECT_LT(Percentile(sphere_normal_errors_deg, 1.0), 10.0);
}

TEST(SynthScene, ImagesShowTheSurfaceColourAtEachProjection) {
  // Absolute registration (a shift common to all views escapes the cross-view test): the
  // colour of a GT surface point, exact at that point, against the image at its projection.
  const SynthScene& scene = TexturedScene();
  std::vector<double> errors;
  for (size_t k = 0; k < scene.surface_points.size(); ++k) {
    const Eigen::Vector3d X = scene.surface_points[k].cast<double>();
    const auto& c = scene.surface_colors[k];
    const double gray = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
    for (const SynthView& v : scene.views) {
      double depth;
      const Eigen::Vector2d xy = ProjectPoint(v.camera, X, &depth);
      int x0, y0;
      double wx, wy;
      if (depth <= 0 || !BilinearCell(v, xy, scene.surface_labels[k], &x0, &y0, &wx, &wy)) continue;
      // LocalGrayRange below reads the 3 x 3 pixels around (x0, y0) and (x0 + 1, y0 + 1).
      if (x0 < 1 || y0 < 1 || x0 + 2 >= v.camera.width || y0 + 2 >= v.camera.height) continue;
      const double gt = InterpolatedDepth(v, xy, scene.surface_labels[k]);
      if (std::abs(gt - depth) > 1e-3 * depth) continue;
      if (LocalGrayRange(v, x0, y0) > 24 || LocalGrayRange(v, x0 + 1, y0 + 1) > 24) continue;
      if (LocalGrayRange(v, x0, y0) < 10) continue;  // flat colour tells nothing about position
      errors.push_back(std::abs(gray - InterpolatedGray(v, x0, y0, wx, wy)));
    }
  }
  std::printf("surface colour vs image: median %.2f p90 %.2f (n=%zu)\n", Percentile(errors, 0.5),
              Percentile(errors, 0.9), errors.size());
  ASSERT_GT(errors.size(), 2000u);
  // Measured: median 1.16, p90 3.5 gray levels; with every sample shifted by half a pixel
  // the median is 2.1 and p90 5.3 (0.2 px: 1.36 / 3.8).
  EXPECT_LT(Percentile(errors, 0.5), 1.5);
  EXPECT_LT(Percentile(errors, 0.9), 4.2);
}

TEST(SynthScene, BoxFacesHaveDistinctLabelsAndOneNormalEach) {
  const SynthScene& scene = TexturedScene();
  std::set<int> box_labels;
  for (size_t id = 0; id < scene.label_names.size(); ++id) {
    if (scene.label_names[id].rfind("box.", 0) == 0) box_labels.insert(static_cast<int>(id));
  }
  ASSERT_EQ(box_labels.size(), 6u);
  std::set<int> seen;
  std::map<int, Eigen::Vector3d> normal_of;
  for (const SynthView& v : scene.views) {
    std::set<int> seen_here;
    for (int y = 0; y < v.camera.height; ++y) {
      for (int x = 0; x < v.camera.width; ++x) {
        const int l = LabelAt(v, x, y);
        if (!box_labels.count(l)) continue;
        seen_here.insert(l);
        const Eigen::Vector3d n_world =
            v.camera.R.transpose() *
            Eigen::Vector3d(v.normal.At(x, y, 0), v.normal.At(x, y, 1), v.normal.At(x, y, 2));
        auto it = normal_of.emplace(l, n_world).first;
        ASSERT_NEAR((it->second - n_world).norm(), 0, 1e-5) << scene.label_names[l];
      }
    }
    EXPECT_GE(seen_here.size(), 2u) << v.name;  // top + at least one side
    seen.insert(seen_here.begin(), seen_here.end());
  }
  EXPECT_GE(seen.size(), 3u);
  // Distinct faces point different ways, so one label never covers two faces.
  for (const auto& [a, na] : normal_of) {
    for (const auto& [b, nb] : normal_of) {
      if (a < b) EXPECT_LT(na.dot(nb), 0.5) << scene.label_names[a] << " " << scene.label_names[b];
    }
  }
}

TEST(SynthScene, SparsePointsAreSeenExactlyByTheirViews) {
  const SynthScene& scene = TexturedScene();
  ASSERT_EQ(scene.model.points.size(), 300u);
  ASSERT_EQ(scene.model.views.size(), scene.views.size());
  int agree = 0, checked = 0, hidden_ok = 0, hidden_checked = 0;
  for (const SparsePoint& p : scene.model.points) {
    ASSERT_GE(p.views.size(), 2u);
    std::set<int> listed(p.views.begin(), p.views.end());
    for (int j = 0; j < static_cast<int>(scene.views.size()); ++j) {
      const SynthView& v = scene.views[j];
      double depth;
      const Eigen::Vector2d xy = ProjectPoint(v.camera, p.xyz, &depth);
      const bool inside = depth > 0 && xy.x() >= 0 && xy.y() >= 0 && xy.x() < v.camera.width &&
                          xy.y() < v.camera.height;
      if (listed.count(j)) {
        ASSERT_TRUE(inside) << "point listed in a view it does not project into";
        const int xn = static_cast<int>(xy.x()), yn = static_cast<int>(xy.y());
        const double gt = InterpolatedDepth(v, xy, LabelAt(v, xn, yn));
        if (gt == 0) continue;  // next to an instance edge
        ++checked;
        agree += std::abs(gt - depth) <= 1e-3 * depth;
      } else if (inside) {
        const int xn = static_cast<int>(xy.x()), yn = static_cast<int>(xy.y());
        const double gt = InterpolatedDepth(v, xy, LabelAt(v, xn, yn));
        if (gt == 0) continue;
        ++hidden_checked;
        hidden_ok += gt < depth * (1 - 1e-3);  // something is in front of it
      }
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_GE(agree, checked * 99 / 100);
  EXPECT_GE(hidden_ok, hidden_checked * 99 / 100);
}

TEST(SynthScene, SurfacePointsLieOnVisibleGeometry) {
  const SynthScene& scene = TexturedScene();
  ASSERT_EQ(scene.surface_points.size(), 20000u);
  ASSERT_EQ(scene.surface_normals.size(), scene.surface_points.size());
  ASSERT_EQ(scene.surface_labels.size(), scene.surface_points.size());
  const int floor = LabelId(scene, "floor");
  const int back = LabelId(scene, "wall.back");
  int seen = 0;
  std::map<int, int> per_label;
  for (size_t i = 0; i < scene.surface_points.size(); ++i) {
    const Eigen::Vector3d X = scene.surface_points[i].cast<double>();
    ASSERT_NEAR(scene.surface_normals[i].norm(), 1.0f, 1e-5f);
    if (scene.surface_labels[i] == floor) ASSERT_NEAR(X.z(), 0.0, 1e-6);
    if (scene.surface_labels[i] == back) ASSERT_NEAR(X.y(), -1.6, 1e-6);
    ++per_label[scene.surface_labels[i]];
    for (const SynthView& v : scene.views) {
      double depth;
      const Eigen::Vector2d xy = ProjectPoint(v.camera, X, &depth);
      if (depth <= 0 || xy.x() < 0 || xy.y() < 0 || xy.x() >= v.camera.width ||
          xy.y() >= v.camera.height) {
        continue;
      }
      const double gt = InterpolatedDepth(v, xy, scene.surface_labels[i]);
      if (gt > 0 && std::abs(gt - depth) <= 1e-3 * depth) {
        ++seen;
        break;
      }
    }
  }
  // The rest sit within a pixel of an instance edge, where the interpolation gives up.
  EXPECT_GE(seen, 20000 * 95 / 100);
  EXPECT_GT(per_label[LabelId(scene, "sphere")], 0);
  EXPECT_GT(per_label[LabelId(scene, "box.+z")], 0);
  // The bottom stands on the floor: only points within the 1e-4 visibility tolerance of its
  // edge count as seen (they are that close to a visible side face).
  EXPECT_LE(per_label[LabelId(scene, "box.-z")], 3);
}

TEST(SynthScene, SameSeedSameImagesOtherSeedOtherTextureSameGeometry) {
  SynthOptions o;
  o.width = 80;
  o.height = 60;
  o.num_views = 5;
  o.gt_surface_points = 500;
  o.num_sparse_points = 50;
  const SynthScene a = RenderSyntheticScene(o);
  const SynthScene b = RenderSyntheticScene(o);
  o.seed = 2;
  const SynthScene c = RenderSyntheticScene(o);
  for (size_t i = 0; i < a.views.size(); ++i) {
    EXPECT_EQ(a.views[i].rgb, b.views[i].rgb);
    EXPECT_EQ(a.views[i].depth.data, b.views[i].depth.data);
    EXPECT_NE(a.views[i].rgb, c.views[i].rgb);
    EXPECT_EQ(a.views[i].depth.data, c.views[i].depth.data);
    EXPECT_EQ(a.views[i].labels, c.views[i].labels);
  }
  ASSERT_EQ(a.model.points.size(), b.model.points.size());
  for (size_t i = 0; i < a.model.points.size(); ++i) {
    EXPECT_EQ(a.model.points[i].xyz, b.model.points[i].xyz);
    EXPECT_EQ(a.model.points[i].views, b.model.points[i].views);
  }
}

TEST(SynthScene, TexturelessSceneHasConstantRoomAndTexturedBox) {
  SynthOptions o = SmallOptions();
  o.scene = "textureless";
  o.num_views = 5;
  o.gt_surface_points = 1000;
  o.num_sparse_points = 50;
  const SynthScene scene = RenderSyntheticScene(o);
  ASSERT_GT(LabelId(scene, "block.+z"), 0);
  std::map<int, std::set<std::array<uint8_t, 3>>> colours;
  for (const SynthView& v : scene.views) {
    for (int y = 0; y < v.camera.height; ++y) {
      for (int x = 0; x < v.camera.width; ++x) {
        if (!InteriorPixel(v, x, y)) continue;
        const uint8_t* p = &v.rgb[3 * (static_cast<size_t>(y) * v.camera.width + x)];
        colours[LabelAt(v, x, y)].insert({p[0], p[1], p[2]});
      }
    }
  }
  // A plane of constant albedo under a directional light has one colour.
  for (const char* name : {"floor", "wall.back", "block.+z"}) {
    EXPECT_EQ(colours[LabelId(scene, name)].size(), 1u) << name;
  }
  EXPECT_GT(colours[LabelId(scene, "box.+x")].size() + colours[LabelId(scene, "box.-y")].size(),
            100u);
}

// --weak_texture: the untextured room gets a faint surface texture (a few gray levels), the
// textured box is unchanged, and the faint texture is multi-view consistent like any albedo.
TEST(SynthScene, WeakTextureIsFaintAndLeavesTexturedSurfacesAlone) {
  SynthOptions o = SmallOptions();
  o.scene = "textureless";
  o.num_views = 5;
  o.gt_surface_points = 1000;
  o.num_sparse_points = 50;
  const SynthScene flat = RenderSyntheticScene(o);
  o.weak_texture = 0.04;
  const SynthScene weak = RenderSyntheticScene(o);
  const int wall = LabelId(weak, "wall.back"), box = LabelId(weak, "box.+x");
  std::set<int> wall_values;
  int max_wall_diff = 0, box_diff = 0;
  for (size_t v = 0; v < weak.views.size(); ++v) {
    const SynthView& a = flat.views[v];
    const SynthView& b = weak.views[v];
    for (int y = 0; y < b.camera.height; ++y) {
      for (int x = 0; x < b.camera.width; ++x) {
        if (!InteriorPixel(b, x, y)) continue;
        const size_t i = 3 * (static_cast<size_t>(y) * b.camera.width + x);
        const int d = std::abs(static_cast<int>(a.rgb[i]) - static_cast<int>(b.rgb[i]));
        if (LabelAt(b, x, y) == wall) {
          wall_values.insert(b.rgb[i]);
          max_wall_diff = std::max(max_wall_diff, d);
        }
        if (LabelAt(b, x, y) == box) box_diff = std::max(box_diff, d);
      }
    }
  }
  EXPECT_GE(wall_values.size(), 4u);           // no longer one colour
  EXPECT_LE(max_wall_diff, 12);                // +-4 % of a gray ~180 wall, shading included
  EXPECT_EQ(box_diff, 0);                      // textured surfaces are untouched
  SynthOptions bad = o;
  bad.weak_texture = 0.9;
  EXPECT_THROW(bad.Check(), Error);
}

TEST(SynthOptions, CheckNamesTheOffendingOption) {
  auto message = [](const SynthOptions& o) {
    try {
      o.Check();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  SynthOptions o;
  EXPECT_EQ(message(o), "");
  o.scene = "marble";
  EXPECT_NE(message(o).find("scene"), std::string::npos);
  o = SynthOptions();
  o.num_views = 1;
  EXPECT_NE(message(o).find("num_views"), std::string::npos);
  o = SynthOptions();
  o.num_views = 20;  // 20 views x 9 degrees leave the 120 degree arc
  EXPECT_NE(message(o).find("view_spacing"), std::string::npos);
  o = SynthOptions();
  o.supersample = 0;
  EXPECT_NE(message(o).find("supersample"), std::string::npos);
  o = SynthOptions();
  o.focal = -5;
  EXPECT_NE(message(o).find("focal"), std::string::npos);
  o = SynthOptions();
  o.ring_radius = 10;
  EXPECT_NE(message(o).find("ring_radius"), std::string::npos);

  SynthWriteOptions w;
  EXPECT_EQ(w.SelectedViews(3), (std::vector<int>{0, 1, 2}));
  w.gt_views = "none";
  EXPECT_TRUE(w.SelectedViews(3).empty());
  w.gt_views = "2,0,2";
  EXPECT_EQ(w.SelectedViews(3), (std::vector<int>{0, 2}));
  for (const char* bad : {"3", "1,", ",1", "a", "-1", "1,,2", ""}) {
    w.gt_views = bad;
    EXPECT_THROW(w.Check(3), Error) << bad;
  }
}

}  // namespace
}  // namespace sdmvs
