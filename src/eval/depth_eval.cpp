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

// Sums over pixels, so that views can be pooled exactly.
struct DepthErrorSums {
  size_t gt_valid = 0;
  size_t estimated = 0;
  size_t within_1 = 0;
  size_t within_2 = 0;
  double abs_error = 0;
  double rel_error = 0;
  std::vector<float> rel_errors;

  void Add(const DepthErrorSums& o) {
    gt_valid += o.gt_valid;
    estimated += o.estimated;
    within_1 += o.within_1;
    within_2 += o.within_2;
    abs_error += o.abs_error;
    rel_error += o.rel_error;
    rel_errors.insert(rel_errors.end(), o.rel_errors.begin(), o.rel_errors.end());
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
    if (!rel_errors.empty()) {
      std::vector<float> copy = rel_errors;
      const size_t mid = copy.size() / 2;
      std::nth_element(copy.begin(), copy.begin() + static_cast<std::ptrdiff_t>(mid), copy.end());
      r.median_rel_error = copy[mid];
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
    }
  }
  return sums;
}

}  // namespace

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
            << "mean_rel" << std::setw(10) << "med_rel" << "\n";
  for (const DepthEvalResult& r : results) {
    std::cout << std::left << std::setw(24) << r.name << std::right << std::setw(10) << r.gt_valid
              << std::fixed << std::setprecision(4) << std::setw(8) << r.valid_share << std::setw(8)
              << r.within_1pct << std::setw(8) << r.within_2pct << std::setw(10)
              << r.within_1pct_of_estimated << std::setw(12) << std::setprecision(5)
              << r.mean_abs_error << std::setw(10) << r.mean_rel_error << std::setw(10)
              << r.median_rel_error << "\n";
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
  }
  return j.dump(2);
}

}  // namespace sdmvs
