#!/usr/bin/env bash
# The performance benchmark on a machine with an NVIDIA OpenCL device: builds
# bench_suite, bench_domains, bench_sampling and cross_device (Release, into build-gpu/), lists the
# OpenCL devices, runs
# bench/bench_suite (`sdmvs run` on the temple and the walnut: wall, stages, peak memory,
# quality) and bench/bench_depth (per-kernel device time, GFLOP/s against the measured peak, on
# one temple view) on the GPU, bench/bench_domains (the load-balanced and the serial domain
# search), then
# bench/cross_device (--configs defaults) on every pair of devices present, like
# scripts/gpu-check.sh (which also runs the sd-mvs configuration and the kernel tests).
# bench/bench_sampling prints the ceiling the cost kernels' inner loop has on the device (the
# same NCC loop alone, per-pixel, across pixels with gathers, and with the gathers taken out).
# Meant to finish in under 8 minutes on a 16-core H100 machine; not yet run on one (no GPU was
# lent when it was written): check the stamps of the first run.
#
#   scripts/gpu-bench.sh [--small] [--device SPEC] [--runs default,acmmp,fast] [--no-cross]
#
# --small shrinks every scene (temple and walnut at 160 px,
#   cross_device at 64 px on the CPU device and the reference only): the dry run for a machine
#   without a GPU.
# --device: the bench_suite device, default gpu (the first GPU; `sdmvs devices` lists the ids,
#   e.g. 1:0), cpu with --small.
# Environment: SDMVS_SHARED_DATA (default: ../shared/data next to the repository) for the
# temple and the walnut; BUILD_DIR (default build-gpu). Logs and JSON lines go to
# $BUILD_DIR/gpu-bench/. Exit status: non-zero when the build or the benchmark fails or a
# cross_device pair misses its targets (2); every step still runs.
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
root="$SDMVS_ROOT"
build="${BUILD_DIR:-$root/build-gpu}"
data="${SDMVS_SHARED_DATA:-$root/../shared/data}"
small=0
cross=1
device=""
runs="default,acmmp,fast"
while [ $# -gt 0 ]; do
  case "$1" in
    --small) small=1 ;;
    --no-cross) cross=0 ;;
    --device) device="$2"; shift ;;
    --runs) runs="$2"; shift ;;
    *) echo "gpu-bench.sh: unknown argument '$1' (see the comment at the top)" >&2; exit 2 ;;
  esac
  shift
done
if [ -z "$device" ]; then
  if [ "$small" -eq 1 ]; then device=cpu; else device=gpu; fi
fi
log="$build/gpu-bench"
mkdir -p "$log"
start=$(date +%s)
stamp() { echo "[gpu-bench $(( $(date +%s) - start )) s] $*"; }

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
jobs="$(sdmvs_build_jobs)"
stamp "configure + build ($jobs jobs) into $build"
if ! cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSDMVS_BUILD_TESTS=ON \
      -DSDMVS_BUILD_BENCH=ON "${launcher[@]}" > "$log/configure.log" 2>&1 ||
   ! cmake --build "$build" --target sdmvs_cli sdmvs-synth bench_suite bench_depth bench_domains bench_sampling cross_device -j"$jobs" > "$log/build.log" 2>&1; then
  tail -30 "$log/configure.log" "$log/build.log" 2>/dev/null
  stamp "build FAILED (logs in $log)"
  exit 1
fi
stamp "built"

export POCL_CACHE_DIR="$build/pocl-cache" SDMVS_CACHE_DIR="$build/kernel-cache"
if command -v clinfo >/dev/null 2>&1; then clinfo -l 2>&1 | tee "$log/clinfo.txt"; fi

status=0
suite_args=(--device "$device" --runs "$runs" --scratch "$log/scratch")
if [ "$small" -eq 1 ]; then suite_args+=(--max_image_size 160); fi
if [ -d "$data" ]; then
  stamp "bench_suite ${suite_args[*]}"
  "$build/bench_suite" --data "$data" "${suite_args[@]}" > "$log/suite.jsonl" 2> "$log/suite_table.txt"
  rc=$?
  cat "$log/suite_table.txt"
  if [ "$rc" -ne 0 ]; then status=$rc; stamp "bench_suite exit $rc"; fi
  depth_args=(--views 6:7 --device "$device" --peak)
  if [ "$small" -eq 1 ]; then depth_args+=(--max_image_size 160); fi
  stamp "bench_depth ${depth_args[*]}"
  "$build/bench_depth" "$data/middlebury_templeSparseRing" "${depth_args[@]}" > "$log/depth.jsonl" 2> "$log/depth_table.txt"
  rc=$?
  cat "$log/depth_table.txt"
  if [ "$rc" -ne 0 ]; then status=$rc; stamp "bench_depth exit $rc"; fi
else
  stamp "no $data: bench_suite and bench_depth skipped"
fi
rm -rf "$log/scratch"

# The domain search both ways (load-balanced work-group argmin, serial per-pixel scan): `auto`
# picks the first on GPUs, the second on CPUs (bench/README.md, bench_domains).
domain_args=(--device "$device")
if [ "$small" -eq 1 ]; then domain_args+=(--width 160 --height 120 --repeats 2); fi
stamp "bench_domains ${domain_args[*]}"
"$build/bench_domains" "${domain_args[@]}" > "$log/domains.jsonl" 2> "$log/domains.log"
rc=$?
cat "$log/domains.jsonl"
if [ "$rc" -ne 0 ]; then status=$rc; stamp "bench_domains exit $rc"; fi

# The cost kernels' inner loop alone in three layouts (bench/README.md, bench_sampling): the
# share of the peak the matching cost can reach on this device at all.
sampling_args=(--device "$device")
if [ "$small" -eq 1 ]; then sampling_args+=(--width 192 --height 96 --no_peak); fi
stamp "bench_sampling ${sampling_args[*]}"
"$build/bench_sampling" "${sampling_args[@]}" > "$log/sampling.jsonl" 2> "$log/sampling_table.txt"
rc=$?
cat "$log/sampling_table.txt"
if [ "$rc" -ne 0 ]; then status=$rc; stamp "bench_sampling exit $rc"; fi

if [ "$cross" -eq 1 ]; then
  cross_args=(--output "$log/cross_scratch" --configs defaults)
  if [ -d "$data" ]; then cross_args+=(--data "$data"); fi
  if [ "$small" -eq 1 ]; then
    cross_args+=(--devices cpu,reference --max_image_size 64
                 --synth_width 64 --synth_height 48 --synth_views 3)
  fi
  stamp "cross_device ${cross_args[*]}"
  "$build/cross_device" "${cross_args[@]}" > "$log/cross_device.log" 2>&1
  rc=$?
  grep '^{' "$log/cross_device.log" > "$log/cross_device.jsonl" || true
  grep -v '^{' "$log/cross_device.log" | tail -40
  if [ "$rc" -ne 0 ]; then status=$rc; stamp "cross_device exit $rc (2 = a pair missed a target)"; fi
  rm -rf "$log/cross_scratch"
fi
stamp "done, exit $status (JSON lines: $log/suite.jsonl, $log/cross_device.jsonl)"
exit "$status"
