#include "sdmvs/mvs/depth/preset_options.h"

#include <iostream>
#include <sstream>

#include "sdmvs/core/error.h"

namespace sdmvs {

PresetOptions PresetNamed(const std::string& name) {
  PresetOptions p;  // the in-class defaults are the `default` preset
  p.name = name;
  if (name == "default") return p;
  if (name == "fast") {
    // Coarse to fine (README "Presets", "Coarse to fine"): the photometric pass at half size,
    // then one photometric and one geometric sweep at the working size, capped at 640 pixels,
    // with half the sources. Against the former 480 px / one geometric pass of two sweeps: the
    // temple 1.12x the time for 1.59x the points inside its box, the walnut 1.08x the time
    // for a better F1 at 1 and 2 mm.
    p.max_image_size = 640;
    p.max_src_images = 5;
    p.num_iterations = 3;
    p.num_geom_passes = 2;
    p.num_geom_iterations = 1;
    p.photometric_scale = "2";
    // Its fewer sweeps leave the normals less settled than default's, so fusion's normal test
    // gets 12.5 degrees instead of 10. Measured from the same fast maps, 12.5 against 10
    // degrees: temple points inside its box + 5 mm 158,044 against 133,885 (12 degrees:
    // 153,508), walnut F1 at 1 mm .9792 against .9806; no extra time (fusion takes ~1 s).
    p.max_normal_error = 12.5;
    return p;
  }
  if (name == "high") {
    // More sweeps so that slow-converging (weakly textured) regions settle; same sources and
    // resolution as default. The 6 photometric sweeps run at half size (coarse to fine), then
    // one photometric and two geometric passes of 3 sweeps at the working size: against the
    // same sweeps without the coarse pass (6 + 3 x 3 at the working size) the temple keeps as
    // many points inside its box (187,186 vs 186,919) and Art / Aloe within 1 % move by +0.27 /
    // -0.13 points, in about 0.6x the time (README "Presets").
    p.num_iterations = 6;
    p.num_geom_passes = 3;
    p.num_geom_iterations = 3;
    p.photometric_scale = "2";
    return p;
  }
  throw Error("--preset '" + name + "': expected " + PresetNames());
}

std::string PresetNames() { return "fast | default | high"; }

void PresetOptions::Check() const {
  if (name != "fast" && name != "default" && name != "high") {
    throw Error("--preset '" + name + "': expected " + PresetNames());
  }
  if (max_image_size < 0) throw Error("--preset " + name + ": max_image_size must be >= 0");
  if (max_src_images < 1 || max_src_images > 32) {
    throw Error("--preset " + name + ": max_src_images must be in 1..32");
  }
  if (cost_scales < 1 || cost_scales > 3) throw Error("--preset " + name + ": cost_scales must be in 1..3");
  if (num_iterations < 1) throw Error("--preset " + name + ": num_iterations must be >= 1");
  if (num_geom_passes < 0 || num_geom_passes > 5) {
    throw Error("--preset " + name + ": num_geom_passes must be in 0..5");
  }
  if (num_geom_iterations < 1) throw Error("--preset " + name + ": num_geom_iterations must be >= 1");
  if (photometric_scale != "auto" && photometric_scale != "1" && photometric_scale != "2" &&
      photometric_scale != "4") {
    throw Error("--preset " + name + ": photometric_scale must be auto, 1, 2 or 4");
  }
  if (!(max_normal_error > 0.0 && max_normal_error <= 180.0)) {
    throw Error("--preset " + name + ": max_normal_error must be in (0, 180] degrees");
  }
  if ((photometric_scale == "2" || photometric_scale == "4") && num_geom_passes < 1) {
    throw Error("--preset " + name + ": photometric_scale " + photometric_scale +
                " needs num_geom_passes >= 1");
  }
}

void PresetOptions::Print() const {
  std::cout << "  preset = " << name << "\n";
  for (const auto& [flag, value] : Flags()) std::cout << "  " << flag.substr(2) << " = " << value << "\n";
}

std::vector<std::pair<std::string, std::string>> PresetOptions::Flags() const {
  std::ostringstream normal_error;  // shortest form, as the banner prints it: 10, 12.5
  normal_error << max_normal_error;
  return {{"--max_image_size", std::to_string(max_image_size)},
          {"--max_src_images", std::to_string(max_src_images)},
          {"--PatchMatch.cost_scales", std::to_string(cost_scales)},
          {"--PatchMatch.num_iterations", std::to_string(num_iterations)},
          {"--PatchMatch.num_geom_passes", std::to_string(num_geom_passes)},
          {"--PatchMatch.num_geom_iterations", std::to_string(num_geom_iterations)},
          {"--PatchMatch.photometric_scale", photometric_scale},
          {"--Fusion.max_normal_error", normal_error.str()}};
}

void PresetOptions::Apply(WorkspaceOptions* workspace, PatchMatchOptions* patch_match,
                          FusionOptions* fusion) const {
  workspace->max_image_size = max_image_size;
  workspace->max_src_images = max_src_images;
  patch_match->cost_scales = cost_scales;
  patch_match->num_iterations = num_iterations;
  patch_match->num_geom_passes = num_geom_passes;
  patch_match->num_geom_iterations = num_geom_iterations;
  patch_match->photometric_scale = photometric_scale;
  fusion->max_normal_error = max_normal_error;
}

}  // namespace sdmvs
