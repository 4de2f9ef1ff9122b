// Host memory of this process as Linux reports it, for benchmarks and reports.
#pragma once
#include <cstdint>

namespace sdmvs {

// Peak resident set of this process in bytes (VmHWM of /proc/self/status); 0 when /proc is
// unavailable.
uint64_t PeakResidentBytes();

// Resets the peak to the current resident set (writes "5" to /proc/self/clear_refs, Linux >=
// 4.0), so that a later PeakResidentBytes() covers only what came after. False when the kernel
// refuses: the peak then stays cumulative.
bool ResetPeakResidentBytes();

// Host memory a run may count on: MemAvailable of /proc/meminfo (free memory plus what the
// kernel can reclaim), or $SDMVS_DEBUG_HOST_MEMORY (a byte count such as "8G": tests pretend a
// machine of that size). 0 when neither says.
uint64_t AvailableHostBytes();

}  // namespace sdmvs
