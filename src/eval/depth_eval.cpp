#include "sdmvs/eval/depth_eval.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

float Median(std::vector<float> values) {
  if (values.empty()) return 0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  return values[mid];
}

// Sums over pixels, so that views can be pooled exactly.
struct DepthErrorSums {
  size_t gt_valid = 0;
  size_t estimated = 0;
  size_t within_1 = 0;
  size_t within_2 = 0;
  double abs_error = 0;
  double rel_error = 0;
  std::vector<float> rel_errors;
  int views = 0;                   // views summed
  double disparity_scale = 0;      // 0: the GT is not on a disparity lattice
  size_t within_one_step = 0;
  std::vector<float> step_errors;  // K / d - K / d_gt

  void Add(const DepthErrorSums& o) {
    gt_valid += o.gt_valid;
    estimated += o.estimated;
    within_1 += o.within_1;
    within_2 += o.within_2;
    abs_error += o.abs_error;
    rel_error += o.rel_error;
    rel_errors.insert(rel_errors.end(), o.rel_errors.begin(), o.rel_errors.end());
    // Pooled views share a lattice only when every view has one with the same K.
    if (views == 0) {
      disparity_scale = o.disparity_scale;
    } else if (std::abs(disparity_scale - o.disparity_scale) > 1e-6 * std::max(1.0, disparity_scale)) {
      disparity_scale = 0;
    }
    views += o.views;
    within_one_step += o.within_one_step;
    step_errors.insert(step_errors.end(), o.step_errors.begin(), o.step_errors.end());
  }

  DepthEvalResult Result(const std::string& name) const {
    DepthEvalResult r;
    r.name = name;
    r.gt_valid = gt_valid;
    r.estimated = estimated;
    auto share = [](size_t a, size_t b) { return b > 0 ? static_cast<double>(a) / b : 0.0; };
    r.valid_share = share(estimated, gt_valid);
    r.within_1pct = share(within_1, gt_valid);
    r.within_2pct = share(within_2, gt_valid);
    r.within_1pct_of_estimated = share(within_1, estimated);
    r.within_2pct_of_estimated = share(within_2, estimated);
    r.mean_abs_error = estimated > 0 ? abs_error / static_cast<double>(estimated) : 0;
    r.mean_rel_error = estimated > 0 ? rel_error / static_cast<double>(estimated) : 0;
    r.median_rel_error = Median(rel_errors);
    if (disparity_scale > 0) {
      r.disparity_scale = disparity_scale;
      r.within_one_step = share(within_one_step, gt_valid);
      r.median_step_error = Median(step_errors);
    }
    return r;
  }
};

bool IsValidDepth(float d) { return std::isfinite(d) && d > 0; }

DepthErrorSums Compare(const DenseMap& depth, const DenseMap& gt) {
  Require(depth.channels == 1 && gt.channels == 1,
          "depth evaluation needs single-channel maps, got " + std::to_string(depth.channels) +
              " and " + std::to_string(gt.channels) + " channels");
  Require(depth.width > 0 && depth.height > 0 && gt.width > 0 && gt.height > 0,
          "depth evaluation: empty map");
  const double aspect = static_cast<double>(depth.width) / depth.height;
  const double gt_aspect = static_cast<double>(gt.width) / gt.height;
  Require(std::abs(aspect / gt_aspect - 1) <= 0.01,
          "depth evaluation: the map (" + std::to_string(depth.width) + "x" +
              std::to_string(depth.height) + ") and the GT (" + std::to_string(gt.width) + "x" +
              std::to_string(gt.height) + ") differ in aspect ratio");
  const bool same_size = depth.width == gt.width && depth.height == gt.height;
  const double sx = static_cast<double>(gt.width) / depth.width;
  const double sy = static_cast<double>(gt.height) / depth.height;
  DepthErrorSums sums;
  sums.views = 1;
  sums.disparity_scale = DisparityLatticeScale(gt);
  const double K = sums.disparity_scale;
  for (int y = 0; y < depth.height; ++y) {
    // The GT pixel under this pixel's centre (continuous centre at +0.5).
    const int gy = same_size ? y : std::min(gt.height - 1, static_cast<int>((y + 0.5) * sy));
    for (int x = 0; x < depth.width; ++x) {
      const int gx = same_size ? x : std::min(gt.width - 1, static_cast<int>((x + 0.5) * sx));
      const float g = gt.At(gx, gy);
      if (!IsValidDepth(g)) continue;
      ++sums.gt_valid;
      const float d = depth.At(x, y);
      if (!IsValidDepth(d)) continue;
      ++sums.estimated;
      const double abs_error = std::abs(static_cast<double>(d) - g);
      const double rel_error = abs_error / g;
      sums.abs_error += abs_error;
      sums.rel_error += rel_error;
      sums.within_1 += rel_error <= 0.01 ? 1 : 0;
      sums.within_2 += rel_error <= 0.02 ? 1 : 0;
      sums.rel_errors.push_back(static_cast<float>(rel_error));
      if (K > 0) {
        const double step_error = K / d - K / g;
        sums.within_one_step += std::abs(step_error) <= 1.0 ? 1 : 0;
        sums.step_errors.push_back(static_cast<float>(step_error));
      }
    }
  }
  return sums;
}

}  // namespace

double DisparityLatticeScale(const DenseMap& gt) {
  std::vector<double> inverse;
  for (const float g : gt.data) {
    if (IsValidDepth(g)) inverse.push_back(1.0 / g);
  }
  if (inverse.size() < 2) return 0;
  std::sort(inverse.begin(), inverse.end());
  inverse.erase(std::unique(inverse.begin(), inverse.end(),
                            [](double a, double b) { return std::abs(a - b) <= 1e-6 * b; }),
                inverse.end());
  if (inverse.size() < 2) return 0;
  double gap = inverse.back() - inverse.front();
  for (size_t i = 1; i < inverse.size(); ++i) gap = std::min(gap, inverse[i] - inverse[i - 1]);
  if (!(gap > 0)) return 0;
  // K from the gap, then refined as the mean of D_i z_i over the distinct values (each D_i the
  // nearest integer), so that one K serves the whole range of D.
  double K = 1.0 / gap, sum = 0;
  for (const double v : inverse) sum += std::round(K * v) / v;
  K = sum / static_cast<double>(inverse.size());
  for (const double v : inverse) {
    const double D = K * v;
    if (D < 0.5 || std::abs(D - std::round(D)) > 0.01) return 0;
  }
  return K;
}

DepthEvalResult EvaluateDepthMap(const DenseMap& depth, const DenseMap& gt) {
  return Compare(depth, gt).Result("");
}

std::vector<DepthEvalResult> EvaluateDepthMaps(const std::string& workspace, const std::string& kind,
                                               const std::string& output_root) {
  Require(kind == "geometric" || kind == "photometric",
          "depth evaluation: the map kind must be geometric or photometric, got '" + kind + "'");
  const fs::path gt_root = fs::path(workspace) / "gt";
  Require(fs::is_directory(gt_root), "depth evaluation: no GT folder '" + gt_root.string() + "'");
  const fs::path out = output_root.empty() ? fs::path(workspace) : fs::path(output_root);
  const std::string suffix = ".depth.bin";
  std::vector<std::string> names;
  for (const auto& entry : fs::recursive_directory_iterator(gt_root)) {
    if (!entry.is_regular_file()) continue;
    const std::string rel = fs::relative(entry.path(), gt_root).generic_string();
    if (rel.size() > suffix.size() && rel.compare(rel.size() - suffix.size(), suffix.size(), suffix) == 0) {
      names.push_back(rel.substr(0, rel.size() - suffix.size()));
    }
  }
  std::sort(names.begin(), names.end());
  std::vector<DepthEvalResult> results;
  DepthErrorSums pooled;
  for (const std::string& name : names) {
    const fs::path estimate = out / "stereo" / "depth_maps" / (name + "." + kind + ".bin");
    if (!fs::is_regular_file(estimate)) {
      std::cout << "no " << kind << " depth map for GT view " << name << " (" << estimate.string()
                << "), skipped\n";
      continue;
    }
    const DenseMap gt = ReadDenseMap((gt_root / (name + suffix)).string());
    const DenseMap depth = ReadDenseMap(estimate.string());
    DepthErrorSums sums;
    try {
      sums = Compare(depth, gt);
    } catch (const Error& e) {
      throw Error(std::string(e.what()) + " (view " + name + ")");
    }
    results.push_back(sums.Result(name));
    pooled.Add(sums);
  }
  Require(!results.empty(), "depth evaluation: no view of '" + workspace + "' has both a GT map in " +
                                gt_root.string() + " and a " + kind + " depth map in " +
                                (out / "stereo" / "depth_maps").string());
  results.push_back(pooled.Result("all"));
  return results;
}

void PrintDepthEval(const std::vector<DepthEvalResult>& results) {
  std::cout << std::left << std::setw(24) << "view" << std::right << std::setw(10) << "gt_valid"
            << std::setw(8) << "valid" << std::setw(8) << "<1%" << std::setw(8) << "<2%"
            << std::setw(10) << "<1%est" << std::setw(12) << "mean_abs" << std::setw(10)
            << "mean_rel" << std::setw(10) << "med_rel" << std::setw(8) << "<1step" << std::setw(10)
            << "med_step" << "\n";
  for (const DepthEvalResult& r : results) {
    std::cout << std::left << std::setw(24) << r.name << std::right << std::setw(10) << r.gt_valid
              << std::fixed << std::setprecision(4) << std::setw(8) << r.valid_share << std::setw(8)
              << r.within_1pct << std::setw(8) << r.within_2pct << std::setw(10)
              << r.within_1pct_of_estimated << std::setw(12) << std::setprecision(5)
              << r.mean_abs_error << std::setw(10) << r.mean_rel_error << std::setw(10)
              << r.median_rel_error;
    if (r.disparity_scale > 0) {
      std::cout << std::setprecision(4) << std::setw(8) << r.within_one_step << std::setw(10)
                << std::setprecision(3) << r.median_step_error;
    }
    std::cout << "\n";
  }
  std::cout.unsetf(std::ios::floatfield);
  std::cout << std::setprecision(6);
}

std::string DepthEvalToJson(const std::vector<DepthEvalResult>& results) {
  nlohmann::json j = nlohmann::json::array();
  for (const DepthEvalResult& r : results) {
    j.push_back({{"view", r.name},
                 {"gt_valid", r.gt_valid},
                 {"estimated", r.estimated},
                 {"valid_share", r.valid_share},
                 {"within_1pct", r.within_1pct},
                 {"within_2pct", r.within_2pct},
                 {"within_1pct_of_estimated", r.within_1pct_of_estimated},
                 {"within_2pct_of_estimated", r.within_2pct_of_estimated},
                 {"mean_abs_error", r.mean_abs_error},
                 {"mean_rel_error", r.mean_rel_error},
                 {"median_rel_error", r.median_rel_error}});
    if (r.disparity_scale > 0) {
      j.back()["disparity_scale"] = r.disparity_scale;
      j.back()["within_one_step"] = r.within_one_step;
      j.back()["median_step_error"] = r.median_step_error;
    }
  }
  return j.dump(2);
}

}  // namespace sdmvs
