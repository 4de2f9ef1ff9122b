#include "sdmvs/util/process_memory.h"

#include "sdmvs/util/byte_size.h"

#include <cstdlib>
#include <fstream>
#include <string>

namespace sdmvs {

uint64_t PeakResidentBytes() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmHWM:") {
      uint64_t kib = 0;
      status >> kib;
      return kib * 1024;
    }
    status.ignore(1 << 20, '\n');
  }
  return 0;
}

bool ResetPeakResidentBytes() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}

uint64_t AvailableHostBytes() {
  if (const char* pretend = std::getenv("SDMVS_DEBUG_HOST_MEMORY")) {
    return ParseByteSize(pretend, "SDMVS_DEBUG_HOST_MEMORY");
  }
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  while (meminfo >> key) {
    if (key == "MemAvailable:") {
      uint64_t kib = 0;
      meminfo >> kib;
      return kib * 1024;
    }
    meminfo.ignore(1 << 20, '\n');
  }
  return 0;
}

}  // namespace sdmvs
