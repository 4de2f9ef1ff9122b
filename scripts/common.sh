# Shared by demo.sh and test.sh (sourced, not run): package install and the CMake build.
# Debian 12 packages only; nothing else is downloaded.

SDMVS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SDMVS_BUILD="${SDMVS_BUILD:-$SDMVS_ROOT/build}"

SDMVS_PACKAGES=(
  build-essential cmake libgtest-dev opencl-headers opencl-clhpp-headers ocl-icd-opencl-dev
  pocl-opencl-icd clinfo libeigen3-dev libopencv-dev libcgal-dev libtbb-dev libgmp-dev
  libmpfr-dev libboost-dev libcli11-dev nlohmann-json3-dev libnanoflann-dev libopenmpi-dev
  openmpi-bin
)
# Only scripts/fuzz.sh needs these (clang with libFuzzer and its sanitizer runtimes).
SDMVS_FUZZ_PACKAGES=(clang libclang-rt-14-dev)
# Only scripts/test.sh needs these: COLMAP (its stereo_fusion and poisson_mesher read an sdmvs
# output folder in tests/pipeline/colmap_workspace_test.cpp) and Chromium (loads report.html
# headless in tests/pipeline/html_report_test.cpp). Those tests skip where the tool is absent.
SDMVS_TEST_PACKAGES=(colmap chromium)

# Installs the packages that are not installed yet (dpkg -s), so a rerun costs nothing.
sdmvs_install_packages() {
  local missing=()
  local package
  for package in "${SDMVS_PACKAGES[@]}"; do
    if ! dpkg -s "$package" 2>/dev/null | grep -q '^Status: install ok installed'; then
      missing+=("$package")
    fi
  done
  if [ "${#missing[@]}" -eq 0 ]; then
    echo "packages: all ${#SDMVS_PACKAGES[@]} installed"
    return 0
  fi
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
      echo "error: missing packages (${missing[*]}) and not root; run as root or install sudo" >&2
      return 1
    fi
    sudo=(sudo)
  fi
  echo "packages: installing ${missing[*]}"
  "${sudo[@]}" apt-get update
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y --no-install-recommends "${missing[@]}"
}

# Parallel build jobs: one per core, but at most one per 2.5 GiB of available memory (a CGAL
# translation unit needs about that much to compile).
sdmvs_build_jobs() {
  local cores mem_kib by_memory
  cores="$(nproc)"
  mem_kib="$(awk '/^MemAvailable:/ {print $2}' /proc/meminfo 2>/dev/null || echo 0)"
  by_memory=$(( mem_kib / (2621440) ))
  if [ "$by_memory" -lt 1 ]; then by_memory=1; fi
  if [ "$by_memory" -lt "$cores" ]; then echo "$by_memory"; else echo "$cores"; fi
}

# sdmvs_build [extra cmake -D arguments...]: Release build into $SDMVS_BUILD.
sdmvs_build() {
  cmake -S "$SDMVS_ROOT" -B "$SDMVS_BUILD" -DCMAKE_BUILD_TYPE=Release "$@"
  cmake --build "$SDMVS_BUILD" -j"$(sdmvs_build_jobs)"
}
