#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a fused point cloud: installs the packages,
# builds sdmvs (Release, into build/) and reconstructs the bundled scene data/demo.
#   scripts/demo.sh [output folder]      (default: build/demo-out)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

output="${1:-$SDMVS_BUILD/demo-out}"
sdmvs_install_packages
# The demo needs only the two programs; scripts/test.sh adds the tests to the same build.
sdmvs_build -DSDMVS_BUILD_TESTS=OFF -DSDMVS_BUILD_BENCH=OFF

"$SDMVS_BUILD/sdmvs" run "$SDMVS_ROOT/data/demo" --output_path "$output"

echo
echo "demo done: the fused point cloud is $output/fused.ply"
echo "(binary PLY with normals and colours; open it in MeshLab, CloudCompare or Open3D)"
