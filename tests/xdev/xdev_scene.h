// The scenes and switch combinations of the cross-device tests: a small synthetic scene with
// exact GT (textured planes, box, sphere, some untextured regions, instance masks) written as a
// workspace, and the PatchMatch options of each configuration the kernels support.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/synth/synthetic_scene.h"

namespace sdmvs::test {

// Writes a synthetic scene of `views` views at width x height into `dir` and loads it.
inline Workspace SmallSyntheticWorkspace(const std::string& dir, int views, int width, int height,
                                         int max_src_images = 3) {
  SynthOptions synth;
  synth.num_views = views;
  synth.width = width;
  synth.height = height;
  synth.gt_surface_points = 1000;
  WriteSyntheticScene(RenderSyntheticScene(synth), dir);
  WorkspaceOptions wo;
  wo.max_src_images = max_src_images;
  return LoadWorkspace(dir, wo);
}

// Few iterations: the suite compares devices, not accuracy.
inline PatchMatchOptions FastOptions() {
  PatchMatchOptions o;
  o.num_iterations = 3;
  o.num_geom_passes = 1;
  o.num_geom_iterations = 2;
  o.seed = 11;
  return o;
}

// FastOptions with every pixel matched and searched: min_texture 0 (only exactly flat windows
// are unmatched) and skip_unmatched false, so the kernels' path that propagates and refines
// unmatched pixels stays compared with the twin.
inline PatchMatchOptions UnskippedOptions() {
  PatchMatchOptions o = FastOptions();
  o.min_texture = 0.0f;
  o.skip_unmatched = false;
  return o;
}

// The full SD-MVS method (FullSdMvsOptions, the one definition) on FastOptions' schedule and
// seed, with its matching cost over 3 levels instead of 1, so that the kernels' multi-scale
// deformed cost (level-l windows deformed by level-l boundaries) stays compared with the twin.
inline PatchMatchOptions SdMvsOptions() {
  const PatchMatchOptions fast = FastOptions();
  PatchMatchOptions o = FullSdMvsOptions();
  o.num_iterations = fast.num_iterations;
  o.num_geom_passes = fast.num_geom_passes;
  o.num_geom_iterations = fast.num_geom_iterations;
  o.seed = fast.seed;
  o.cost_scales = 3;
  return o;
}

// Every value of every switch the kernels have, in few combinations (each distinct combination
// builds its own programs, the dominant cost of a cold run): the two reference configurations
// (defaults, full SD-MVS) and three mixes that cover the remaining values.
inline std::vector<std::pair<std::string, PatchMatchOptions>> SwitchConfigurations() {
  std::vector<std::pair<std::string, PatchMatchOptions>> configs;
  configs.emplace_back("defaults", FastOptions());
  configs.emplace_back("sd-mvs", SdMvsOptions());
  PatchMatchOptions o = FastOptions();
  o.refine = "gipuma";
  o.cost_scales = 2;
  o.min_texture = 2.0f;
  o.skip_unmatched = true;
  o.domain_search = "balanced";
  configs.emplace_back("gipuma, 2 scales, min_texture, balanced", o);
  o = UnskippedOptions();
  o.refine = "none";
  o.cost_patch = "deformed";
  o.prop_scales = 3;
  o.weight_pc = 0.2f;
  configs.emplace_back("none, deformed patch, acmmp 3 scales, w_pc, unskipped", o);
  o = FastOptions();
  o.refine = "spherical";
  o.propagation = "deformed";
  o.prop_scales = 2;
  o.cost_scales = 3;
  o.domain_search = "serial";
  configs.emplace_back("spherical, deformed prop 2 scales, square 3 scales", o);
  return configs;
}

}  // namespace sdmvs::test
