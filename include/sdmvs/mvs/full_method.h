// The full SD-MVS configuration of the switches (DESIGN §3.9), kept next to the defaults it
// departs from, so the ablation, the benchmarks and the tests start from one definition.
#pragma once
#include "sdmvs/mvs/patch_match_options.h"

namespace sdmvs {

// Every SD-MVS part switched on (DESIGN §3.9): deformed cost patch, 3 cost scales, deformed
// propagation over 3 levels, spherical refinement, EM, initial weights (1, 0.2, 0.2). The
// PatchMatchOptions defaults are the ACMMP-class baseline.
PatchMatchOptions FullSdMvsOptions();

}  // namespace sdmvs
