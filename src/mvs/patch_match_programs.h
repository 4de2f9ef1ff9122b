// Program options of the PatchMatch kernels, shared by the host driver and the kernel tests.
#pragma once
#include <string>

#include "sdmvs/mvs/patch_match_options.h"

namespace sdmvs {

constexpr int kDomainTile = 32;     // pixels per work-group of the load-balanced domain search
constexpr int kDomainChunk = 1024;  // (pixel, domain, candidate) triples per reduction round

// -D options of the PatchMatch program (common.cl ... filter.cl) for num_sources sources.
std::string PatchMatchProgramOptions(const PatchMatchOptions& options, int num_sources);

// -D options of kernels/domains.cl for these options; `device_type` ("cpu", "gpu", ...)
// resolves domain_search auto.
std::string DomainProgramOptions(const PatchMatchOptions& options, const std::string& device_type);

}  // namespace sdmvs
