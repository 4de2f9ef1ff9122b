// PatchMatchOptions::Check / Print. Every error names the option as the CLI spells it and
// echoes the bad value, with the allowed range or list.
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/mvs/depth/full_method.h"

#include <cmath>
#include <string>
#include <iostream>
#include <sstream>
#include <vector>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

std::string Join(const std::vector<std::string>& values) {
  std::string text;
  for (size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + values[i];
  return text;
}

template <typename T>
std::string Text(T value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void CheckRange(const char* field, int value, int low, int high) {
  Require(value >= low && value <= high, std::string("--PatchMatch.") + field + " " +
                                             std::to_string(value) + ": must be in " +
                                             std::to_string(low) + ".." + std::to_string(high));
}

void CheckPositive(const char* field, float value, const char* unit) {
  Require(std::isfinite(value) && value > 0,
          std::string("--PatchMatch.") + field + " " + Text(value) + ": must be a positive " + unit);
}

void CheckNonNegative(const char* field, float value, const char* unit) {
  Require(std::isfinite(value) && value >= 0,
          std::string("--PatchMatch.") + field + " " + Text(value) + ": must be a non-negative " +
              unit);
}

void CheckNamed(const char* field, const std::string& value,
                const std::vector<std::string>& allowed) {
  for (const std::string& name : allowed) {
    if (value == name) return;
  }
  throw Error(std::string("--PatchMatch.") + field + " '" + value +
              "': allowed values are " + Join(allowed));
}

}  // namespace

int PatchMatchOptions::PhotometricScale() const {
  if (photometric_scale == "1") return 1;
  if (photometric_scale == "2") return 2;
  if (photometric_scale == "4") return 4;
  throw Error("--PatchMatch.photometric_scale '" + photometric_scale +
              "': not a number of a workspace's schedule (auto is resolved by "
              "ResolvePhotometricScale; allowed values are auto, 1, 2, 4)");
}

void PatchMatchOptions::Check() const {
  CheckRange("window_radius", window_radius, 1, 15);
  CheckRange("window_step", window_step, 1, 4);
  CheckPositive("sigma_spatial", sigma_spatial, "number of pixels");
  CheckPositive("sigma_color", sigma_color, "number of gray levels");
  CheckNamed("cost_patch", cost_patch, {"square", "deformed"});
  CheckNamed("deformed_offset", deformed_offset, {"auto", "paper", "minimal"});
  CheckNamed("deformed_where", deformed_where, {"crossing", "everywhere"});
  CheckRange("cost_scales", cost_scales, 1, 3);
  CheckRange("num_iterations", num_iterations, 1, 1000);
  CheckRange("num_geom_passes", num_geom_passes, 0, 5);
  CheckRange("num_geom_iterations", num_geom_iterations, 1, 1000);
  CheckNamed("photometric_scale", photometric_scale, {"auto", "1", "2", "4"});
  Require(photometric_scale == "auto" || photometric_scale == "1" || num_geom_passes >= 1,
          "--PatchMatch.photometric_scale " + photometric_scale +
              ": needs --PatchMatch.num_geom_passes >= 1 (pass 1 brings the maps to the "
              "working size)");
  CheckNonNegative("weight_ms", weight_ms, "weight");
  CheckNonNegative("weight_rp", weight_rp, "weight");
  CheckNonNegative("weight_pc", weight_pc, "weight");
  Require(weight_ms + weight_rp + weight_pc > 0, "--PatchMatch.weight_ms/weight_rp/weight_pc: all zero");
  CheckPositive("geom_max_cost", geom_max_cost, "number of pixels");
  CheckNamed("geom_parts", geom_parts, {"same", "baseline"});
  CheckRange("num_view_samples", num_view_samples, 1, 64);
  CheckNamed("propagation", propagation, {"acmmp", "deformed"});
  CheckRange("prop_scales", prop_scales, 1, 3);
  CheckNamed("domain_search", domain_search, {"auto", "balanced", "serial"});
  CheckNonNegative("min_texture", min_texture, "number of gray levels");
  CheckNonNegative("multiscale_max_texture", multiscale_max_texture, "number of gray levels");
  const float side = static_cast<float>(2 * window_radius + 1);
  Require(std::isfinite(deformed_min_side) && deformed_min_side >= 3 &&
              deformed_min_side <= 4 * side,
          "--PatchMatch.deformed_min_side " + Text(deformed_min_side) + ": must be in [3, 4L = " +
              Text(4 * side) + "] pixels");
  CheckNamed("refine", refine, {"none", "gipuma", "acmmp", "spherical"});
  CheckNonNegative("filter_min_cost", filter_min_cost, "cost");
  CheckNamed("em", em, {"off", "on"});
  // The M-step splits weight_rp + weight_pc between the two terms, each at least em_eta.
  const float em_budget = weight_rp + weight_pc;
  Require(std::isfinite(em_eta) && em_eta >= 0 && (em == "off" || em_eta <= 0.5f * em_budget),
          "--PatchMatch.em_eta " + Text(em_eta) + ": must be in [0, (weight_rp + weight_pc) / 2 = " +
              Text(0.5f * em_budget) + "]");
  Require(std::isfinite(max_output_cost) && max_output_cost > 0 && max_output_cost <= 2,
          "--PatchMatch.max_output_cost " + Text(max_output_cost) +
              ": must be in (0, 2] (costs are 1 - NCC)");
  Require(rescue_min_agreeing >= 0 && rescue_min_agreeing <= 32,
          "--PatchMatch.rescue_min_agreeing " + std::to_string(rescue_min_agreeing) +
              ": must be in 0..32 (0 = never)");
  Require(std::isfinite(agree_max_reproj_error) && agree_max_reproj_error > 0,
          "--PatchMatch.agree_max_reproj_error " + Text(agree_max_reproj_error) + ": must be > 0 pixels");
  Require(std::isfinite(agree_max_depth_diff) && agree_max_depth_diff > 0 && agree_max_depth_diff < 1,
          "--PatchMatch.agree_max_depth_diff " + Text(agree_max_depth_diff) + ": must be in (0, 1)");
}

void PatchMatchOptions::Print() const {
  std::cout << std::boolalpha << "[PatchMatch]\n";
  VisitPatchMatchOptions(*this, [](const char* name, const auto& value, const char*) {
    std::cout << "  " << name << " = " << value << "\n";
  });
}

PatchMatchOptions PatchMatchOptions::ForPass(bool geometric) const {
  PatchMatchOptions pass = *this;
  if (geometric && geom_parts == "baseline") {
    const PatchMatchOptions baseline;
    pass.cost_patch = baseline.cost_patch;
    pass.cost_scales = baseline.cost_scales;
    pass.propagation = baseline.propagation;
    pass.prop_scales = baseline.prop_scales;
    pass.refine = baseline.refine;
  }
  return pass;
}

PatchMatchOptions FullSdMvsOptions() {
  PatchMatchOptions o;
  o.cost_patch = "deformed";
  // One cost level, not DESIGN's 3: C_ms = c_0. Propagation keeps its 3 levels. Measured at
  // full size (walnut at 640 px, the method otherwise as below), 1 level against 2 levels for
  // windows flatter than 4 gray levels: walnut F1 at 1 mm .9831 against .9805, Art within 1 %
  // 81.07 % against 79.34 %, the temple's share inside its box 95.17 % against 91.90 %, the
  // weakly textured synthetic scene 90.55 % against 90.12 %; only the textured synthetic scene
  // loses (90.25 % against 90.67 %). With the geometric passes on the baseline's square
  // level-0 window (geom_parts), the coarse level only blurs the photometric pass.
  o.cost_scales = 1;
  // The paper deforms the windows that cross an instance boundary; mid-instance windows stay
  // square (measured at 320 px against deforming every window: Middlebury Art within 1 %
  // 61.3 % against 51.2 %, the temple's share inside its box 53.7 % against 51.2 %).
  // multiscale_max_texture takes effect only with --PatchMatch.cost_scales 2|3 (coarse levels
  // then only for windows flatter than 4 gray levels at level 0).
  o.deformed_where = "crossing";
  o.multiscale_max_texture = 4.0f;
  o.propagation = "deformed";
  o.prop_scales = 3;
  o.refine = "spherical";
  o.em = "on";
  o.weight_ms = 1.0f;
  o.weight_rp = 0.2f;
  o.weight_pc = 0.2f;
  // The masks, the coarse level and the spherical refinement shape the photometric pass; the
  // geometric passes refine with the square patch at level 0 and ACMMP's refinement (see
  // PatchMatchOptions::geom_parts for the numbers).
  o.geom_parts = "baseline";
  return o;
}

PatchMatchOptions MethodOptions(const std::string& method) {
  if (method == "acmmp") return PatchMatchOptions();
  if (method == "sdmvs") return FullSdMvsOptions();
  throw Error("--method '" + method + "': expected " + MethodNames());
}

std::vector<std::pair<std::string, std::string>> MethodFlags(const std::string& method) {
  const PatchMatchOptions chosen = MethodOptions(method);
  std::vector<std::string> defaults;
  const PatchMatchOptions baseline;
  VisitPatchMatchOptions(baseline, [&](const char*, const auto& value, const char*) {
    std::ostringstream out;
    out << std::boolalpha << value;
    defaults.push_back(out.str());
  });
  std::vector<std::pair<std::string, std::string>> flags;
  size_t i = 0;
  VisitPatchMatchOptions(chosen, [&](const char* name, const auto& value, const char*) {
    std::ostringstream out;
    out << std::boolalpha << value;
    if (out.str() != defaults[i++]) flags.emplace_back(std::string("--PatchMatch.") + name, out.str());
  });
  return flags;
}

std::string MethodNames() { return "acmmp | sdmvs"; }

}  // namespace sdmvs
