#!/usr/bin/env bash
# Installs, builds and runs the test suite; exits non-zero on any failure.
#
#   scripts/test.sh          everything (what CI runs)
#   scripts/test.sh --fast   the unit and physics tests without the slow
#                            suites (ctest -L 'unit|physics' -LE slow): the
#                            inner loop, builds only those two executables
# Extra arguments go to ctest (e.g. -R Checkpoint, -L robustness).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ ${1:-} == --fast ]]; then
  shift
  ./scripts/build.sh vibrotriax vibrotriax_unit_tests vibrotriax_physics_tests
  cd "${BUILD_DIR:-build}"
  exec ctest --output-on-failure -j"$(nproc)" --timeout 600 -L 'unit|physics' -LE slow "$@"
fi
./scripts/build.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure -j1 --timeout 600 "$@"
