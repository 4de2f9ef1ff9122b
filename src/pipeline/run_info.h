// run.info: every option a run, depth or fuse command had in force, as INI sections that
// `--config` reads back (the keys are the flag names). The start banner stays short and names
// this file; --verbose prints the same text at the start.
#pragma once
#include <string>

#include "sdmvs/pipeline/commands.h"

namespace sdmvs {

// Which option groups a command has in force.
struct OptionGroups {
  bool depth = false;    // method, preset, device ..., [PatchMatch], [Segmentation]
  bool fusion = false;   // [Fusion]
  bool surface = false;  // clean, mesh, [Cleanup], [Mesh]
};

std::string OptionsIni(const ReconstructionOptions& options, const OptionGroups& groups);

}  // namespace sdmvs
