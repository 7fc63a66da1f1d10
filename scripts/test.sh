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
# The tests of the real programs our users run (ctest labels paraview,
# slurm, yade, lammps) need those programs, which the scripts named below install
# (as root; CI runs them first, in steps of their own). Without one, its
# tests are left out here with a note saying so; with
# VT_REQUIRE_EXTERNAL=1 (what .ci/run sets) a missing program is a failure
# instead, and the tests themselves fail, never skip, when run by hand.
exclude=()
missing() {
  local label=$1 program=$2 installer=$3
  command -v "$program" >/dev/null 2>&1 && return 0
  if [[ ${VT_REQUIRE_EXTERNAL:-0} == 1 ]]; then
    echo "test.sh: $program is not installed, and VT_REQUIRE_EXTERNAL=1: run $installer" >&2
    exit 1
  fi
  echo "test.sh: NOTE: $program is not installed: the '$label' tests are left out (run $installer to include them)" >&2
  exclude+=("$label")
}
missing paraview pvbatch scripts/install-paraview.sh
missing slurm sinfo scripts/slurm/local-cluster.sh
missing yade yade scripts/install-yade.sh
missing lammps lmp scripts/install-lammps.sh
excluded=()
((${#exclude[@]})) && excluded=(-LE "^($(IFS='|'; echo "${exclude[*]}"))\$")
cd "${BUILD_DIR:-build}"
ctest --output-on-failure -j"$(nproc)" --timeout 900 "${excluded[@]}" "$@"
