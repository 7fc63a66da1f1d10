#!/usr/bin/env bash
# Installs what is missing and builds vibrotriax (Release) into build/.
# BUILD_DIR and BUILD_TYPE may be set in the environment.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
