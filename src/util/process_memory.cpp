#include "sdmvs/util/process_memory.h"

#include "sdmvs/util/byte_size.h"

#include <cstdlib>
#include <fstream>
#include <string>

namespace sdmvs {

namespace {

// The bytes of a "<key> <n> kB" line of a /proc file (0 when it has none).
uint64_t ProcKibField(const char* path, const std::string& wanted) {
  std::ifstream file(path);
  std::string key;
  while (file >> key) {
    if (key == wanted) {
      uint64_t kib = 0;
      file >> kib;
      return kib * 1024;
    }
    file.ignore(1 << 20, '\n');
  }
  return 0;
}

}  // namespace

uint64_t PeakResidentBytes() { return ProcKibField("/proc/self/status", "VmHWM:"); }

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
  return ProcKibField("/proc/meminfo", "MemAvailable:");
}

}  // namespace sdmvs
