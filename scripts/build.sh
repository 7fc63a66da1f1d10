#!/usr/bin/env bash
# Installs what is missing and builds vibrotriax (Release) into build/: the
# given targets (e.g. `vibrotriax`, the CLI alone), or everything.
# BUILD_DIR and BUILD_TYPE may be set in the environment.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build_dir" -j"$(nproc)" "${targets[@]}"
