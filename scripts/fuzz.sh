#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan) into build-fuzz/ and runs each
# for a bounded time, one after another (one process: the CI machine has 2 cores). Not part of
# the default test run.
#   scripts/fuzz.sh [seconds per target, default 60] [target ...]   (default: every target)
# The corpus each run grows is build-fuzz/corpus/<target>/ (read together with fuzz/seeds/ and
# tests/fuzz_corpus/). An input that crashes, hangs, allocates too much or trips a sanitizer is
# written to build-fuzz/artifacts/<target>/; fix the reader, then copy the input to
# tests/fuzz_corpus/<target>/ so that test_fuzzregress keeps checking it.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

SDMVS_PACKAGES+=("${SDMVS_FUZZ_PACKAGES[@]}")
sdmvs_install_packages

seconds="${1:-60}"
if [ "$#" -gt 0 ]; then shift; fi
build="$SDMVS_ROOT/build-fuzz"

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S "$SDMVS_ROOT" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang "${launcher[@]}" \
  -DSDMVS_BUILD_FUZZERS=ON -DSDMVS_BUILD_TESTS=OFF -DSDMVS_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" --target fuzzers -j"$(sdmvs_build_jobs)"

targets=("$@")
if [ "${#targets[@]}" -eq 0 ]; then
  for dir in "$SDMVS_ROOT"/fuzz/seeds/*/; do targets+=("$(basename "$dir")"); done
fi

# Limits: inputs up to 64 KiB; one allocation over 256 MiB, or 2 GiB resident, is a reader
# trusting a count from the file (every reader must bound what it allocates by the input's
# size, which is at most 64 KiB here); 10 s for one input is a hang.
failed=()
for target in "${targets[@]}"; do
  corpus="$build/corpus/$target"
  artifacts="$build/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  inputs=("$corpus" "$SDMVS_ROOT/fuzz/seeds/$target")
  if [ -d "$SDMVS_ROOT/tests/fuzz_corpus/$target" ]; then
    inputs+=("$SDMVS_ROOT/tests/fuzz_corpus/$target")
  fi
  case "$target" in  # fuzz/dicts/: keywords and awkward numbers the mutator would rarely guess
    colmap_*_txt) dict=colmap_text ;;
    colmap_*_bin) dict=colmap_bin ;;
    mvsnet_*) dict=mvsnet ;;
    *) dict="$target" ;;
  esac
  options=(-max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -malloc_limit_mb=256
           -timeout=10 -print_final_stats=1 -artifact_prefix="$artifacts/")
  if [ -f "$SDMVS_ROOT/fuzz/dicts/$dict.dict" ]; then
    options+=(-dict="$SDMVS_ROOT/fuzz/dicts/$dict.dict")
  fi
  echo "=== fuzz_$target for ${seconds} s"
  if ! "$build/fuzz/fuzz_$target" "${options[@]}" "${inputs[@]}" 2>"$build/fuzz_$target.log"; then
    failed+=("$target")
    grep -E "^==[0-9]+==ERROR|runtime error|^SUMMARY|deadly signal|Test unit written" \
      "$build/fuzz_$target.log" | head -n 20 || true
  fi
  grep -E "^stat::number_of_executed_units|^#[0-9]+ +DONE" "$build/fuzz_$target.log" | tail -n 2 || true
done

if [ "${#failed[@]}" -gt 0 ]; then
  echo "fuzz: failures in ${failed[*]} (inputs under $build/artifacts/, logs $build/fuzz_<target>.log)"
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, no failures"
