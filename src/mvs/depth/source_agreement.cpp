#include "sdmvs/mvs/depth/source_agreement.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "mvs/fusion/fusion_rule.h"
#include "sdmvs/core/error.h"

namespace sdmvs {

std::vector<uint8_t> CountAgreeingSources(const DenseMap& depth, const Camera& ref_camera,
                                          const std::vector<PatchMatchView>& sources,
                                          double max_reproj_error, double max_depth_diff) {
  const int W = depth.width, H = depth.height;
  Require(W == ref_camera.width && H == ref_camera.height,
          "source agreement: the depth map is " + std::to_string(W) + "x" + std::to_string(H) +
              " but its camera " + std::to_string(ref_camera.width) + "x" + std::to_string(ref_camera.height));
  const fusion_rule::ProjectionCache rc(ref_camera, W, H);
  const double max_reproj_sq = max_reproj_error * max_reproj_error;
  std::vector<uint8_t> count(static_cast<size_t>(W) * H, 0);
  for (const PatchMatchView& source : sources) {
    if (source.depth == nullptr) continue;
    const DenseMap& map = *source.depth;
    Require(map.width == source.camera.width && map.height == source.camera.height,
            "source agreement: a source's depth map is " + std::to_string(map.width) + "x" +
                std::to_string(map.height) + " but its camera " + std::to_string(source.camera.width) +
                "x" + std::to_string(source.camera.height));
    const fusion_rule::ProjectionCache sc(source.camera, map.width, map.height);
    const float* src_depth = map.Plane(0);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const size_t pixel = static_cast<size_t>(y) * W + x;
        const double d = depth.Plane(0)[pixel];
        if (!(d > 0) || !std::isfinite(d) || count[pixel] == 255) continue;
        size_t src_pixel = 0;
        if (!fusion_rule::ProjectToSource(sc, fusion_rule::PixelPoint(rc, pixel, d), &src_pixel)) continue;
        Eigen::Vector3d point;
        if (fusion_rule::DepthAgrees(Eigen::Vector2d(x + 0.5, y + 0.5), d, rc, sc, src_pixel,
                                     src_depth[src_pixel], max_reproj_sq, max_depth_diff, &point)) {
          ++count[pixel];
        }
      }
    }
  }
  return count;
}

}  // namespace sdmvs
