#include "mvs/depth/problem_packing.h"

#include <algorithm>
#include <cmath>

#include "mvs/depth/pyramid.h"
#include "mvs/depth/source_params.h"
#include "sdmvs/core/error.h"

namespace sdmvs {

uint32_t RngIteration(int pass, int iteration, int color) {
  return static_cast<uint32_t>(pass) * 1024u + static_cast<uint32_t>(iteration) * 2u +
         static_cast<uint32_t>(color) + 1u;
}

int BoundaryLevels(const PatchMatchOptions& o) {
  int levels = 0;
  if (o.cost_patch == "deformed") levels = std::max(levels, o.cost_scales);
  if (o.propagation == "deformed") levels = std::max(levels, o.prop_scales);
  if (o.cost_patch == "deformed" && o.refine == "spherical") levels = std::max(levels, kSphericalRounds);
  return levels;
}

PackedProblem PackProblem(const PatchMatchInput& in, const PatchMatchOptions& opt) {
  PackedProblem p;
  const int S = static_cast<int>(in.sources.size());
  p.view = "view " + std::to_string(in.view_id);
  const std::string& view = p.view;
  Require(S >= 1 && S <= 32, view + ": " + std::to_string(S) +
                                 " source views; PatchMatch needs 1 to 32 (--max_src_images)");
  Require(in.depth_min > 0 && in.depth_max > in.depth_min,
          view + ": invalid depth range [" + std::to_string(in.depth_min) + ", " +
              std::to_string(in.depth_max) + "] (set --depth_min/--depth_max)");
  const int W = in.ref.camera.width, H = in.ref.camera.height;
  const size_t N = static_cast<size_t>(W) * H;
  const int levels = opt.cost_scales;
  p.view_id = in.view_id;
  p.pass = in.pass;
  p.width = W;
  p.height = H;
  p.num_sources = S;
  p.K = {static_cast<float>(in.ref.camera.fx()), static_cast<float>(in.ref.camera.fy()),
         static_cast<float>(in.ref.camera.cx()), static_cast<float>(in.ref.camera.cy())};
  p.geometric = in.geometric;
  p.depth_min = static_cast<float>(in.depth_min);
  p.depth_max = static_cast<float>(in.depth_max);
  p.boundary_levels = BoundaryLevels(opt);

  // Image pyramids of the reference and the sources, back to back, and the view table.
  p.info.assign(static_cast<size_t>(1 + S) * kViewInfoStride, 0);
  p.params.assign(static_cast<size_t>(S) * kSourceParamStride, 0.0f);
  size_t depth_floats = 0;
  for (int v = 0; v <= S; ++v) {
    const PatchMatchView& pv = v == 0 ? in.ref : in.sources[v - 1];
    const Pyramid pyramid = BuildPyramid(pv.gray, pv.camera.width, pv.camera.height, levels);
    for (int l = 0; l < levels; ++l) {
      p.info[v * kViewInfoStride + 3 * l + 0] = pyramid.levels[l].width;
      p.info[v * kViewInfoStride + 3 * l + 1] = pyramid.levels[l].height;
      p.info[v * kViewInfoStride + 3 * l + 2] = static_cast<int>(p.images.size() + pyramid.levels[l].offset);
    }
    p.images.insert(p.images.end(), pyramid.data.begin(), pyramid.data.end());
    if (v == 0) continue;
    const auto params = PackSourceParams(in.ref.camera, pv.camera);
    std::copy(params.begin(), params.end(), p.params.begin() + static_cast<size_t>(v - 1) * kSourceParamStride);
    p.info[v * kViewInfoStride + kViewInfoExtra] = static_cast<int>(depth_floats);
    if (in.geometric) depth_floats += static_cast<size_t>(pv.camera.width) * pv.camera.height;
  }
  // SampleCorner8 (kernels/common.cl) reads the right-hand neighbour pair with one load even
  // at a level's last column (weighted by exactly 0 there); this finite tail keeps that read
  // inside the buffer. PatchMatchBuffers::For counts it.
  p.images.push_back(0.0f);
  p.weights = {in.weights[0] >= 0 ? in.weights[0] : opt.weight_ms,
               in.weights[1] >= 0 ? in.weights[1] : opt.weight_rp,
               in.weights[2] >= 0 ? in.weights[2] : opt.weight_pc};
  p.m_step = in.em_pixels != nullptr && in.init != nullptr && in.geometric;
  p.keep_source_costs = p.m_step;
  p.photo_consistency = p.weights[2] > 0 || p.m_step;
  p.depths.assign(std::max<size_t>(depth_floats, 1), 0.0f);
  if (in.geometric) {
    for (int j = 0; j < S; ++j) {
      const Camera& c = in.sources[j].camera;
      const DenseMap* d = in.sources[j].depth;
      Require(d && d->width == c.width && d->height == c.height,
              view + ": geometric pass needs the depth map of source " + std::to_string(j) +
                  " at " + std::to_string(c.width) + "x" + std::to_string(c.height));
      std::copy(d->Plane(0), d->Plane(0) + static_cast<size_t>(c.width) * c.height,
                p.depths.begin() + p.info[(j + 1) * kViewInfoStride + kViewInfoExtra]);
    }
  }
  p.init_depth.assign(1, 0.0f);
  p.init_normal.assign(3, 0.0f);
  p.use_init = in.init != nullptr;
  if (p.use_init) {
    Require(in.init->width == W && in.init->height == H && in.init->channels >= 4,
            view + ": previous-pass map has the wrong size");
    p.init_depth.assign(in.init->Plane(0), in.init->Plane(0) + N);
    p.init_normal.assign(in.init->Plane(1), in.init->Plane(1) + 3 * N);
  }

  p.prior.assign(opt.planar_prior ? 4 * N : 4, 0.0f);
  if (in.prior) {
    Require(opt.planar_prior, view + ": a planar prior was given but --PatchMatch.planar_prior is off");
    Require(in.prior->width == W && in.prior->height == H && in.prior->channels == 4,
            view + ": planar prior map has the wrong size");
    for (size_t i = 0; i < N; ++i) {
      const float depth = in.prior->Plane(0)[i];
      if (!(depth > 0.0f) || !std::isfinite(depth)) continue;
      for (int c = 0; c < 3; ++c) p.prior[4 * i + c] = in.prior->Plane(1 + c)[i];
      p.prior[4 * i + 3] = depth;
    }
  }

  // Labels of every level the boundary distances are needed at, back to back; the level-0
  // labels also serve the deformed propagation's same-instance test.
  p.labels.assign(1, 0);
  if (p.boundary_levels > 0) {
    LabelMap level0;
    if (in.labels) {
      Require(in.labels->width == W && in.labels->height == H,
              view + ": instance labels are " + std::to_string(in.labels->width) + "x" +
                  std::to_string(in.labels->height) + ", the image is " + std::to_string(W) + "x" +
                  std::to_string(H));
      level0 = *in.labels;
    } else {
      level0.width = W;
      level0.height = H;
      level0.labels.assign(N, 1);
    }
    const std::vector<LabelMap> pyramid =
        LabelPyramid(level0, std::max(p.boundary_levels, opt.prop_scales));
    p.labels.clear();
    for (int l = 0; l < static_cast<int>(pyramid.size()); ++l) {
      p.boundary_width[l] = pyramid[l].width;
      p.boundary_height[l] = pyramid[l].height;
      p.boundary_offset[l] = static_cast<int>(p.labels.size());
      p.labels.insert(p.labels.end(), pyramid[l].labels.begin(), pyramid[l].labels.end());
      p.info[kViewInfoExtra + l] = p.boundary_offset[l];
    }
  }
  return p;
}

}  // namespace sdmvs
