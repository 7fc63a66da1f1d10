#!/usr/bin/env bash
# Builds vibrotriax with AddressSanitizer + UndefinedBehaviorSanitizer into
# build-sanitize/ (-DVIBROTRIAX_SANITIZE=ON, RelWithDebInfo, GCC) and runs the
# fast part of the test suite there. Exits non-zero on any failed test or any
# sanitizer report, from the test binary or from a `vibrotriax` child it ran.
#
#   scripts/sanitize.sh            # build, then the fast subset
#   SANITIZE_ALL=1 scripts/sanitize.sh   # every test (much slower)
#   BUILD_DIR=... JOBS=... CTEST_ARGS="-R Robustness" scripts/sanitize.sh
#   scripts/sanitize.sh --ci       # the CI step: a smaller build and subset
#
# --ci (what .ci/run runs, most of it the build): builds only the CLI and
# the unit, physics and robustness test executables (config, checksum,
# checkpoints, contact law, neighbour and cell lists, packing, outputs, the
# robustness mutations and the CLI fault tests; not the cli kind) at -O1 -g1
# in build-sanitize-ci/, with VT_ROBUSTNESS_CASES=300 mutations per
# campaign instead of 1400/1200. -O1 is what the sanitizers' authors
# recommend; -g1 (line tables) still gives file:line in every report.
#
# Left out by default (the slow label: CMakeLists.txt VT_SLOW_SUITES),
# because they only repeat long physics runs that the other tests already
# cover under the sanitizers (each takes minutes here).
#
# Sanitizer options (also written to build-sanitize/sanitizer-env.sh, so that
# a test can be rerun by hand with the same settings):
# - reports go to files (log_path), not to stderr: several tests check that
#   stderr holds exactly one error line, and a report must not be mistaken for
#   the program's own output. The script prints every report file and fails
#   if there is one.
# - exitcode=86 for both sanitizers: a report in a `vibrotriax` child can
#   never look like its own exit codes (0, 1, 2, 130, 143).
# - OpenMP: GCC's libgomp is not instrumented; ASan and UBSan do not report
#   false positives in it (ThreadSanitizer would, which is why it is not
#   used here). Its thread pool stays allocated until exit and is reachable,
#   so LeakSanitizer does not report it either; lsan.supp is there should a
#   libgomp or HDF5 version leak at exit (it is empty of real entries now).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
ci=0
[[ ${1:-} == --ci ]] && ci=1
./scripts/install-deps.sh
jobs=${JOBS:-2}

build_start=$(date +%s)
if ((ci)); then
  build_dir=${BUILD_DIR:-build-sanitize-ci}
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVIBROTRIAX_SANITIZE=ON \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" >/dev/null
  cmake --build "$build_dir" -j"$jobs" --target vibrotriax vibrotriax_unit_tests \
    vibrotriax_physics_tests vibrotriax_robustness_tests
else
  build_dir=${BUILD_DIR:-build-sanitize}
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVIBROTRIAX_SANITIZE=ON >/dev/null
  cmake --build "$build_dir" -j"$jobs"
fi
echo "sanitize: build took $(( $(date +%s) - build_start )) s"

log_dir="$root/$build_dir/sanitizer-logs"
rm -rf "$log_dir"
mkdir -p "$log_dir"
common="log_path=$log_dir/report:exitcode=86:print_summary=1"
export ASAN_OPTIONS="$common:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1"
export UBSAN_OPTIONS="$common:print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/scripts/lsan.supp:print_suppressions=0"
cat >"$build_dir/sanitizer-env.sh" <<EOF
export ASAN_OPTIONS='$ASAN_OPTIONS'
export UBSAN_OPTIONS='$UBSAN_OPTIONS'
export LSAN_OPTIONS='$LSAN_OPTIONS'
EOF

ctest_filter=(-LE slow)
[[ ${SANITIZE_ALL:-0} == 1 ]] && ctest_filter=()

start=$(date +%s)
status=0
if ((ci)); then
  # Each executable in one process, so that its shared fixtures (the small
  # reference run) are made once, not once per test as under ctest.
  slow=$(cat "$build_dir/slow-suites.gtest-filter")
  for kind in unit physics robustness; do
    (cd "$build_dir" && VT_ROBUSTNESS_CASES=${VT_ROBUSTNESS_CASES:-300} \
       timeout 1200 "./vibrotriax_${kind}_tests" "--gtest_filter=-$slow") || status=$?
  done
else
  (cd "$build_dir" && ctest --output-on-failure -j1 --timeout 1200 "${ctest_filter[@]}" \
     ${CTEST_ARGS:-}) || status=$?
fi
echo "sanitize: tests took $(( $(date +%s) - start )) s"

reports=("$log_dir"/report*)
if [[ -e ${reports[0]} ]]; then
  echo "sanitize: ${#reports[@]} sanitizer report(s):" >&2
  for r in "${reports[@]}"; do
    echo "=== $r" >&2
    cat "$r" >&2
  done
  status=1
fi
if ((status == 0)); then
  echo "sanitize: clean (ASan + UBSan, no reports)"
fi
exit "$status"
