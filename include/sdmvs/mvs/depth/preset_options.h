// Named speed/quality presets (`sdmvs run|depth --preset fast|default|high`): one value for each
// option that trades time for quality. `default` is exactly the option defaults, so a run
// without --preset and one with `--preset default` are the same run.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/mvs/depth/patch_match_options.h"

namespace sdmvs {

struct PresetOptions {
  std::string name = "default";  // fast | default | high
  int max_image_size = 0;        // pixels, longest image side; 0 = full resolution
  int max_src_images = 10;       // source views per reference view
  int cost_scales = 1;           // pyramid levels of the matching cost (1..3)
  int num_iterations = 3;        // photometric sweeps (red + black)
  int num_geom_passes = 2;       // geometric passes after the photometric one
  int num_geom_iterations = 2;   // sweeps per geometric pass
  std::string photometric_scale = "auto";  // photometric pass's image side divisor: auto | 1 (off) | 2 | 4
  double max_normal_error = 10.0;  // degrees, fusion's normal test (--Fusion.max_normal_error)

  void Check() const;  // throws Error naming --preset
  void Print() const;  // to stdout, one "  name = value" line per field

  // The preset as command-line flags of sdmvs run / depth ("--max_src_images", "5"), in the
  // spelling of apps/sdmvs.cpp, so the CLI can apply exactly the ones the user did not give.
  std::vector<std::pair<std::string, std::string>> Flags() const;

  // Writes the preset's values into the option structs (library users without the CLI).
  void Apply(WorkspaceOptions* workspace, PatchMatchOptions* patch_match, FusionOptions* fusion) const;
};

// The preset called `name`: fast | default | high. Throws Error("--preset '<name>': ...").
PresetOptions PresetNamed(const std::string& name);

// "fast | default | high", for help texts.
std::string PresetNames();

}  // namespace sdmvs
