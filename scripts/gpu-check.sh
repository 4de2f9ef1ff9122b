#!/usr/bin/env bash
# The cross-device check for a machine with a GPU (DESIGN §6): builds sdmvs (Release, into
# build-gpu/), lists the OpenCL devices, runs bench/cross_device on every pair of devices present
# (e.g. NVIDIA vs PoCL vs the scalar C++ reference) on the synthetic scene and the temple at
# reduced size, then the kernel tests (test_kernels, test_xdev) on every device
# (SDMVS_DEVICES=all). Sized to finish in under 8 minutes on a 16-core machine.
#
#   scripts/gpu-check.sh [--no-tests] [cross_device options...]
#
# Environment: SDMVS_SHARED_DATA (default: ../shared/data next to the repository) for the
# temple; BUILD_DIR (default build-gpu). Logs and the JSON lines go to $BUILD_DIR/gpu-check/.
# Exit status: non-zero when the build fails, a pair misses a target (cross_device exit 2) or a
# test fails; every step still runs.
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
root="$SDMVS_ROOT"
build="${BUILD_DIR:-$root/build-gpu}"
data="${SDMVS_SHARED_DATA:-$root/../shared/data}"
run_tests=1
args=()
for arg in "$@"; do
  if [ "$arg" = "--no-tests" ]; then run_tests=0; else args+=("$arg"); fi
done
log="$build/gpu-check"
mkdir -p "$log"
start=$(date +%s)
stamp() { echo "[gpu-check $(( $(date +%s) - start )) s] $*"; }

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
jobs="$(sdmvs_build_jobs)"
stamp "configure + build ($jobs jobs) into $build"
targets=(cross_device)
if [ "$run_tests" -eq 1 ]; then targets+=(test_kernels test_xdev); fi
if ! cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSDMVS_BUILD_TESTS=ON \
      -DSDMVS_BUILD_BENCH=ON "${launcher[@]}" > "$log/configure.log" 2>&1 ||
   ! cmake --build "$build" --target "${targets[@]}" -j"$jobs" > "$log/build.log" 2>&1; then
  tail -30 "$log/configure.log" "$log/build.log" 2>/dev/null
  stamp "build FAILED (logs in $log)"
  exit 1
fi
stamp "built"

export POCL_CACHE_DIR="$build/pocl-cache" SDMVS_CACHE_DIR="$build/kernel-cache"
if command -v clinfo >/dev/null 2>&1; then clinfo -l 2>&1 | tee "$log/clinfo.txt"; fi

status=0
stamp "cross_device (every device pair)"
data_args=()
if [ -d "$data" ]; then data_args=(--data "$data"); else stamp "no $data: the temple is skipped"; fi
"$build/cross_device" "${data_args[@]}" --output "$log/scratch" "${args[@]}" 2>&1 | tee "$log/cross_device.log"
rc=${PIPESTATUS[0]}
grep '^{' "$log/cross_device.log" > "$log/cross_device.jsonl" || true
if [ "$rc" -ne 0 ]; then status=$rc; stamp "cross_device exit $rc (2 = a pair missed a target)"; fi
rm -rf "$log/scratch"

if [ "$run_tests" -eq 1 ]; then
  for t in test_kernels test_xdev; do
    stamp "$t on every device (SDMVS_DEVICES=all)"
    if ! SDMVS_DEVICES=all "$build/$t" > "$log/$t.log" 2>&1; then
      status=1
      grep -E '^\[  FAILED|Failure' "$log/$t.log" | head -20
    fi
    grep -E '^\[  (PASSED|FAILED) ' "$log/$t.log"
  done
fi
stamp "done, exit $status (logs in $log)"
exit "$status"
