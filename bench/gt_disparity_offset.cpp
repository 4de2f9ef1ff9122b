// gt_disparity_offset: which constant offset delta on a Middlebury 2005/2006 scene's stored
// integer disparities D makes its ground truth most photo-consistent, and where a depth map
// sits against it.
//
// The shared Art and Aloe workspaces store D for view1 (and view5) between views four spacings
// apart, so adjacent views are D / 8 half-size pixels apart (../shared/data/README.md). Warping
// view r into every other view k with x_k = x_r - (k - r)(D + delta) / 8 and measuring the mean
// absolute gray difference over GT-valid, textured pixels (horizontal gradient > 4 gray levels)
// gives each pair's error curve over delta in [-1, 1]. A GT whose D was rounded has its minimum
// at delta 0; one whose D was truncated (floor) at about +0.5: the true disparity then lies
// in [D, D + 1).
// With --depth_map (a geometric map of view r from `sdmvs depth`), it also prints the median of
// K / Z - D over the same pixels (K = 8 f B: 5560 for Art, 5128 for Aloe), the offset of our
// depths against the stored D in the same units.
//
//   gt_disparity_offset <scene> [--view 1] [--depth_map <map.bin>] [--scale K]
//
// One JSON line on stdout, a table on stderr.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/io/dense_map_io.h"

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("gt_disparity_offset: the photo-consistent offset of a Middlebury GT's integer disparities");
  std::string scene, depth_map;
  int view = 1;
  double scale = 0;
  app.add_option("scene", scene, "Middlebury workspace (images/viewK.png, dispR.png)")->required();
  app.add_option("--view", view, "reference view with GT disparity (1 or 5)")->capture_default_str();
  app.add_option("--depth_map", depth_map, "a depth map of the reference view to place against D");
  app.add_option("--scale", scale, "K = 8 f B of Z = K / D (default 8 * image width)");
  CLI11_PARSE(app, argc, argv);
  try {
    const std::string disp_path = scene + "/disp" + std::to_string(view) + ".png";
    // The images' gray values as the depth stage sees them (LoadImage); D is an 8-bit gray PNG.
    const sdmvs::Image disp = sdmvs::LoadImage(disp_path);
    const sdmvs::Image ref = sdmvs::LoadImage(scene + "/images/view" + std::to_string(view) + ".png");
    sdmvs::Require(ref.width == disp.width && ref.height == disp.height,
                   "'" + disp_path + "' and the view differ in size");
    const int W = ref.width, H = ref.height;
    const auto D = [&](int x, int y) { return static_cast<double>(disp.gray[static_cast<size_t>(y) * W + x]); };
    const auto at = [&](const sdmvs::Image& image, int x, int y) {
      return static_cast<double>(image.gray[static_cast<size_t>(y) * W + x]);
    };
    if (scale <= 0) scale = 8.0 * W;  // f = W, adjacent baseline 1 (the shared workspaces)

    // GT-valid, textured pixels: the warp error says nothing where the image is flat.
    std::vector<std::pair<int, int>> pixels;
    for (int y = 0; y < H; ++y) {
      for (int x = 1; x + 1 < W; ++x) {
        const double gx = 0.5 * std::abs(at(ref, x + 1, y) - at(ref, x - 1, y));
        if (D(x, y) > 0 && gx > 4.0) pixels.emplace_back(x, y);
      }
    }
    sdmvs::Require(!pixels.empty(), "'" + disp_path + "' has no valid textured pixel");

    nlohmann::json pairs = nlohmann::json::array();
    std::vector<double> best_deltas;
    std::fprintf(stderr, "view%d -> k   best delta   error there   at 0      at +0.5\n", view);
    for (int k = 0; k < 7; ++k) {
      if (k == view) continue;
      const sdmvs::Image src = sdmvs::LoadImage(scene + "/images/view" + std::to_string(k) + ".png");
      sdmvs::Require(src.width == W && src.height == H, "view" + std::to_string(k) + " differs in size");
      double best_error = INFINITY, best_delta = 0, at_zero = 0, at_half = 0;
      for (int step = -10; step <= 10; ++step) {
        const double delta = 0.1 * step;
        double sum = 0;
        size_t n = 0;
        for (const auto& [px, py] : pixels) {
          const double xk = px - (k - view) * (D(px, py) + delta) / 8.0;
          if (!(xk >= 0 && xk <= W - 2)) continue;
          const int x0 = static_cast<int>(xk);
          const double t = xk - x0;
          const double v = at(src, x0, py) * (1 - t) + at(src, x0 + 1, py) * t;
          sum += std::abs(v - at(ref, px, py));
          ++n;
        }
        const double error = n ? sum / n : INFINITY;
        if (error < best_error) {
          best_error = error;
          best_delta = delta;
        }
        if (step == 0) at_zero = error;
        if (step == 5) at_half = error;
      }
      best_deltas.push_back(best_delta);
      std::fprintf(stderr, "view%d -> %d   %+.1f         %.3f         %.3f     %.3f\n", view, k,
                   best_delta, best_error, at_zero, at_half);
      pairs.push_back({{"source", k}, {"best_delta", best_delta}, {"error", best_error},
                       {"error_at_0", at_zero}, {"error_at_half", at_half}});
    }
    nlohmann::json out = {{"scene", scene}, {"view", view}, {"pixels", pixels.size()},
                          {"pairs", pairs}, {"median_best_delta", Median(best_deltas)}};
    std::fprintf(stderr, "median best delta over the pairs: %+.2f (%zu textured GT pixels)\n",
                 Median(best_deltas), pixels.size());
    if (!depth_map.empty()) {
      const sdmvs::DenseMap map = sdmvs::ReadDenseMap(depth_map);
      sdmvs::Require(map.width == W && map.height == H,
                     "'" + depth_map + "' is not the size of the view");
      std::vector<double> offsets;
      for (const auto& [px, py] : pixels) {
        const double z = map.data[static_cast<size_t>(py) * W + px];
        if (z > 0) offsets.push_back(scale / z - D(px, py));
      }
      const double median = Median(offsets);
      out["depth_map"] = depth_map;
      out["median_map_offset"] = median;
      out["map_pixels"] = offsets.size();
      std::fprintf(stderr, "median K / Z - D of the depth map: %+.2f (%zu of those pixels)\n",
                   median, offsets.size());
    }
    std::cout << out.dump() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
