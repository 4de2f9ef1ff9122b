#!/usr/bin/env bash
# Installs the packages (skipped when present), builds sdmvs with its tests (Release, into
# build/) and runs the whole test suite. Then builds the tests again with AddressSanitizer +
# UndefinedBehaviorSanitizer (preset asan of CMakePresets.json, gcc, into build-asan/) and runs
# them under the sanitizers, kernels on PoCL included. SDMVS_ASAN=0 skips the second pass.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

SDMVS_PACKAGES+=("${SDMVS_TEST_PACKAGES[@]}")
sdmvs_install_packages
sdmvs_build -DSDMVS_BUILD_TESTS=ON -DSDMVS_BUILD_BENCH=ON
(cd "$SDMVS_BUILD" && ctest --output-on-failure)

if [ "${SDMVS_ASAN:-1}" = 0 ]; then
  echo "asan: skipped (SDMVS_ASAN=0)"
  exit 0
fi
# The sanitizer options live in the test preset (CMakePresets.json cannot hold comments, so
# here is why):
# - UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1: undefined behaviour fails the test that
#   hits it, with a stack, instead of a warning in the log.
# - ASAN_OPTIONS=abort_on_error=1: a finding ends the test process at once (ctest reports the
#   test as failed); detect_leaks stays on.
# - LSAN_OPTIONS=suppressions=scripts/lsan.supp: PoCL and its LLVM never free their compiler
#   state; the file suppresses leaks allocated inside libpocl / libLLVM only (see there).
# - The unit tests only: the groups that drive the sdmvs binary end to end (cli, dist, errors,
#   pipeline; SDMVS_TEST_GROUPS_EXCLUDE in the preset) are left out. They took 245 s of the
#   normal suite's 490 s on the project VM and exercise the same library code.
# - -O1 and no UBSan in the units that include CGAL (SDMVS_CGAL_UNITS_WITHOUT_UBSAN, see
#   CMakeLists.txt) keep the build affordable: measured on the 2-core project VM, a cold build
#   (no ccache) took 17 min of CPU (19.5 min wall at load average 4-5, shared machine) and the
#   223 tests 7.6 min of CPU (6.6 min wall at load 1.5-2.7), every test included. With -O2 and
#   UBSan everywhere the build took 31 min of CPU.
cd "$SDMVS_ROOT"
cmake --preset asan
cmake --build --preset asan -j"$(sdmvs_build_jobs)"
ctest --preset asan
