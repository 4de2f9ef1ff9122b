// The sparse-point region of interest: trimming, growth, the flat-scene floor, too few points,
// and on the shared scenes, that it holds every object the data's README boxes (and all but a
// handful of the walnut's reference points) while it leaves out the temple's support.
#include "sdmvs/io/region_of_interest.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/io/workspace.h"
#include "test_support.h"

namespace sdmvs {
namespace {

std::vector<SparsePoint> GridPoints(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n) {
  std::vector<SparsePoint> points;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        SparsePoint p;
        const Eigen::Vector3d t(i / (n - 1.0), j / (n - 1.0), k / (n - 1.0));
        p.xyz = lo + (hi - lo).cwiseProduct(t);
        p.views = {0, 1};
        points.push_back(p);
      }
    }
  }
  return points;
}

TEST(SparseRoi, TrimsStrayPointsAndGrowsByTheExtent) {
  // 10^3 points in [0,1] x [0,2] x [0,4], plus 3 strays far out on +x (0.3 % < 0.5 %).
  std::vector<SparsePoint> points = GridPoints({0, 0, 0}, {1, 2, 4}, 10);
  for (int s = 0; s < 3; ++s) {
    SparsePoint p;
    p.xyz = Eigen::Vector3d(50 + s, 1, 1);
    points.push_back(p);
  }
  SparseRoiOptions options;
  options.margin = 0.25;
  options.min_extent_fraction = 0;  // growth by each axis's own extent only
  const SparseRoi roi = EstimateSparseRoi(points, options);
  ASSERT_TRUE(roi.found);
  EXPECT_EQ(roi.points, 1003);
  // floor(0.005 * 1003) = 5 points cut at each end: on +x the 3 strays and 2 grid points at
  // x = 1 (100 share it), so the trimmed box is still [0,1] x [0,2] x [0,4].
  EXPECT_NEAR(roi.min.x(), -0.25, 1e-12);
  EXPECT_NEAR(roi.max.x(), 1.25, 1e-12);
  EXPECT_NEAR(roi.min.y(), -0.5, 1e-12);
  EXPECT_NEAR(roi.max.y(), 2.5, 1e-12);
  EXPECT_NEAR(roi.min.z(), -1.0, 1e-12);
  EXPECT_NEAR(roi.max.z(), 5.0, 1e-12);

  // Without trimming the strays stretch the box to x = 52 (+ 25 % of 52).
  options.trim_fraction = 0;
  EXPECT_NEAR(EstimateSparseRoi(points, options).max.x(), 52 + 0.25 * 52, 1e-9);
}

TEST(SparseRoi, FlatScenesKeepRoomOffTheirPlane) {
  // Points on the plane z = 3 (a wall): the z axis grows by margin * 0.25 * the longest extent.
  const std::vector<SparsePoint> points = GridPoints({0, 0, 3}, {8, 4, 3}, 8);
  SparseRoiOptions options;  // margin 0.25, min_extent_fraction 0.25
  const SparseRoi roi = EstimateSparseRoi(points, options);
  ASSERT_TRUE(roi.found);
  EXPECT_NEAR(roi.min.z(), 3 - 0.25 * 0.25 * 8, 1e-12);
  EXPECT_NEAR(roi.max.z(), 3 + 0.25 * 0.25 * 8, 1e-12);
  EXPECT_NEAR(roi.max.x(), 8 + 0.25 * 8, 1e-12);
  EXPECT_NEAR(roi.max.y(), 4 + 0.25 * 4, 1e-12);  // 4 >= 0.25 * 8: its own extent
}

TEST(SparseRoi, TooFewOrDegeneratePointsGiveNoRegion) {
  SparseRoiOptions options;
  std::vector<SparsePoint> points = GridPoints({0, 0, 0}, {1, 1, 1}, 3);  // 27 < 50
  SparseRoi roi = EstimateSparseRoi(points, options);
  EXPECT_FALSE(roi.found);
  EXPECT_EQ(roi.points, 27);
  options.min_points = 27;
  EXPECT_TRUE(EstimateSparseRoi(points, options).found);
  // Non-finite points do not count.
  points[0].xyz.x() = std::nan("");
  EXPECT_FALSE(EstimateSparseRoi(points, options).found);
  EXPECT_EQ(EstimateSparseRoi(points, options).points, 26);
  // All at one place: no extent, no region.
  std::vector<SparsePoint> same(100);
  for (SparsePoint& p : same) p.xyz = Eigen::Vector3d(1, 2, 3);
  EXPECT_FALSE(EstimateSparseRoi(same, SparseRoiOptions()).found);
  EXPECT_FALSE(EstimateSparseRoi({}, SparseRoiOptions()).found);
}

TEST(SparseRoi, OptionsCheckNamesTheField) {
  SparseRoiOptions options;
  options.margin = -0.1;
  try {
    options.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--roi_margin"), std::string::npos) << e.what();
  }
  options = SparseRoiOptions();
  options.trim_fraction = 0.5;
  EXPECT_THROW(options.Check(), Error);
  WorkspaceOptions workspace;
  workspace.roi = "box";
  try {
    workspace.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--roi must be one of sparse, none; got 'box'"),
              std::string::npos)
        << e.what();
  }
  workspace = WorkspaceOptions();
  workspace.roi_margin = std::nan("");
  EXPECT_THROW(workspace.Check(), Error);
}

bool Contains(const SparseRoi& roi, const Eigen::Vector3d& p) {
  return (p.array() >= roi.min.array()).all() && (p.array() <= roi.max.array()).all();
}

std::string Scene(const std::string& name) {
  const std::string data = test::SharedDataDir();
  if (data.empty() || !std::filesystem::is_directory(data + "/" + name)) return "";
  return data + "/" + name;
}

// The README's published boxes of the two rings lie inside the default region; the temple's
// region still leaves out most of the room below and around it.
TEST(SparseRoi, MiddleburyRingsKeepTheirPublishedBoxes) {
  struct Ring {
    const char* name;
    Eigen::Vector3d lo, hi;
  };
  const Ring rings[] = {
      {"middlebury_templeSparseRing", {-0.073568, 0.021728, -0.012445}, {0.028855, 0.181892, 0.062736}},
      {"middlebury_dinoSparseRing", {-0.061897, -0.018874, -0.057845}, {0.010897, 0.068227, 0.015495}}};
  for (const Ring& ring : rings) {
    const std::string root = Scene(ring.name);
    SDMVS_SKIP_IF_MISSING(root.empty(), "no " << ring.name);
    const Workspace ws = LoadWorkspace(root, WorkspaceOptions());
    ASSERT_TRUE(ws.has_roi) << ring.name;
    EXPECT_EQ(ws.roi_source, "sparse");
    SparseRoi roi;
    roi.min = ws.roi_min;
    roi.max = ws.roi_max;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? ring.hi.x() : ring.lo.x(), (c & 2) ? ring.hi.y() : ring.lo.y(),
                                   (c & 4) ? ring.hi.z() : ring.lo.z());
      EXPECT_TRUE(Contains(roi, corner)) << ring.name << " corner " << corner.transpose();
    }
    // Not the whole room: each side at most 60 % of the box's extent beyond it (the temple's
    // stray sparse points reach 11 cm, 70 % of its largest extent, above its z maximum).
    const Eigen::Vector3d extent = ring.hi - ring.lo;
    EXPECT_TRUE(((ring.lo - ws.roi_min).array() < 0.6 * extent.array()).all()) << ring.name;
    EXPECT_TRUE(((ws.roi_max - ring.hi).array() < 0.6 * extent.array()).all()) << ring.name;
  }
}

// The walnut's sparse points miss its top (7 mm of a 27 mm extent): the default margin still
// keeps all but a handful of the 42,114 reference points.
TEST(SparseRoi, WalnutKeepsItsReferenceCloud) {
  const std::string root = Scene("robovision_walnut_2016_10_24__17_43_17");
  SDMVS_SKIP_IF_MISSING(root.empty(), "no walnut data");
  const Workspace ws = LoadWorkspace(root, WorkspaceOptions());
  ASSERT_TRUE(ws.has_roi);
  SparseRoi roi;
  roi.min = ws.roi_min;
  roi.max = ws.roi_max;
  std::ifstream in(root + "/reference/reference.ply");
  ASSERT_TRUE(in) << "reference.ply";
  std::string line;
  while (std::getline(in, line) && line != "end_header") {
  }
  size_t total = 0, outside = 0;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    Eigen::Vector3d p;
    if (!(fields >> p.x() >> p.y() >> p.z())) continue;
    ++total;
    outside += !Contains(roi, p);
  }
  EXPECT_EQ(total, 42114u);
  EXPECT_LE(outside, 10u) << "of " << total;
  // With a 10 % margin the box would cut off the walnut's top (the margin is the reason).
  SparseRoiOptions tight;
  tight.margin = 0.10;
  const SparseRoi small = EstimateSparseRoi(ws.model.points, tight);
  EXPECT_LT(small.max.y(), 0.0250);
}

// Sparse by default, none on request, --bbox wins over both.
TEST(SparseRoi, WorkspaceChoosesTheRegion) {
  const std::string root = Scene("middlebury_templeSparseRing");
  SDMVS_SKIP_IF_MISSING(root.empty(), "no temple data");
  WorkspaceOptions options;
  Workspace ws = LoadWorkspace(root, options);
  EXPECT_TRUE(ws.has_roi);
  EXPECT_EQ(ws.roi_source, "sparse");
  EXPECT_EQ(ws.roi_points, 1444);
  const SparseRoi direct = EstimateSparseRoi(ws.model.points, SparseRoiOptions());
  EXPECT_EQ(ws.roi_min, direct.min);
  EXPECT_EQ(ws.roi_max, direct.max);
  const double depth_min = ws.problems[0].depth_min;  // the depth ranges do not change

  options.roi = "none";
  ws = LoadWorkspace(root, options);
  EXPECT_FALSE(ws.has_roi);
  EXPECT_EQ(ws.problems[0].depth_min, depth_min);

  options.roi = "sparse";
  options.bbox = "-0.073568,0.021728,-0.012445,0.028855,0.181892,0.062736";
  ws = LoadWorkspace(root, options);
  EXPECT_TRUE(ws.has_roi);
  EXPECT_EQ(ws.roi_source, "bbox");
  EXPECT_EQ(ws.roi_max.y(), 0.181892);
  EXPECT_NE(ws.problems[0].depth_min, depth_min);  // --bbox sets the depth range from its corners
}

}  // namespace
}  // namespace sdmvs
