// The full SD-MVS configuration of the switches (DESIGN §3.9), kept next to the defaults it
// departs from, so the CLI (`--method sdmvs`), the ablation, the benchmarks and the tests start
// from one definition.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "sdmvs/mvs/depth/patch_match_options.h"

namespace sdmvs {

// Every SD-MVS part switched on (DESIGN §3.9): deformed cost patch (one cost scale: the
// coarse levels measurably hurt, see patch_match_options.cpp), deformed propagation over 3
// levels, spherical refinement, EM, initial weights (1, 0.2, 0.2). The PatchMatchOptions
// defaults are the ACMMP-class baseline; both leave windows flatter than half a gray level
// unmatched (min_texture 0.5) and their pixels alone in propagation and refinement
// (skip_unmatched).
PatchMatchOptions FullSdMvsOptions();

// The options of a named method: "acmmp" (the PatchMatchOptions defaults) or "sdmvs"
// (FullSdMvsOptions()). Throws Error("--method '<name>': ...") for any other name.
PatchMatchOptions MethodOptions(const std::string& method);

// The fields where `method` departs from the defaults, as (--PatchMatch.<field>, value) pairs in
// the CLI's spelling, so the CLI can set exactly those the user did not give.
std::vector<std::pair<std::string, std::string>> MethodFlags(const std::string& method);

// "acmmp | sdmvs", for help texts.
std::string MethodNames();

}  // namespace sdmvs
