// The scenes and switch combinations of the cross-device tests: a small synthetic scene with
// exact GT (textured planes, box, sphere, some untextured regions, instance masks) written as a
// workspace, and the PatchMatch options of each configuration the kernels support.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/patch_match_options.h"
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
// are unmatched) and skip_unmatched false, the defaults before session 22, so the kernels' path
// that propagates and refines unmatched pixels stays compared with the twin.
inline PatchMatchOptions UnskippedOptions() {
  PatchMatchOptions o = FastOptions();
  o.min_texture = 0.0f;
  o.skip_unmatched = false;
  return o;
}

// The full SD-MVS configuration: deformed patch (only where the square one crosses an
// instance boundary) over 3 scales (the coarse ones only for windows flatter than 4 gray
// levels), deformed propagation over 3 scales, spherical refinement, EM on, w_pc 0.2, flat
// pixels left alone by the update (the defaults' min_texture and skip_unmatched); the
// geometric passes with the baseline's matching parts (the step-agreement tests call the
// kernels with these options directly, so the deformed geometric steps stay covered there).
inline PatchMatchOptions SdMvsOptions() {
  PatchMatchOptions o = FastOptions();
  o.cost_patch = "deformed";
  o.deformed_where = "crossing";
  o.multiscale_max_texture = 4.0f;
  o.cost_scales = 3;
  o.propagation = "deformed";
  o.prop_scales = 3;
  o.refine = "spherical";
  o.em = "on";
  o.weight_pc = 0.2f;
  o.geom_parts = "baseline";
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
