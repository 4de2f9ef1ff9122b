#!/usr/bin/env bash
# Installs the packages (skipped when present), builds sdmvs with its tests (Release, into
# build/) and runs the whole test suite.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

sdmvs_install_packages
sdmvs_build -DSDMVS_BUILD_TESTS=ON -DSDMVS_BUILD_BENCH=ON
cd "$SDMVS_BUILD"
ctest --output-on-failure
