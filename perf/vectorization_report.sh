#!/usr/bin/env bash
# Which loops of the step's kernels GCC vectorised, and why the others not:
# recompiles src/engine/contact_kernel.cpp (the wall loop; the pair loop of
# src/engine/detail/pair_loop.hpp), src/engine/pair_loop_gathers.cpp (the
# pair loop's build with gathers), src/engine/force_sum.cpp and
# src/engine/integrator.cpp with the flags of a configured build plus -fopt-info-vec-optimized
# -fopt-info-vec-missed, and prints a short summary per source line.
#   perf/vectorization_report.sh [BUILD_DIR]     (default: build)
#   perf/vectorization_report.sh build-scalar    (should list no vectorised loop)
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
flags_file=$build_dir/src/engine/CMakeFiles/vt_engine.dir/flags.make
if [[ ! -f $flags_file ]]; then
  echo "no $flags_file: configure $build_dir first (scripts/build.sh, or perf/run.sh)" >&2
  exit 2
fi
# The Makefile generator writes the exact compile line of the engine here.
flag() { sed -n "s/^$1 = //p" "$flags_file"; }
cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build_dir/CMakeCache.txt")
defines=$(flag CXX_DEFINES)
includes=$(flag CXX_INCLUDES)
cxx_flags=$(flag CXX_FLAGS)
echo "compiler: $cxx"
echo "flags:    $cxx_flags"
# The line is written for a shell (the -mtune-ctrl option is quoted, for its
# commas and carets): split it the way make's shell does.
eval "compile=(${cxx:-c++} $defines $includes $cxx_flags)"

# Each entry: the file compiled, the file whose loops are reported, and the
# options CMake adds to that file alone. The pair loop lives in a header and
# is built twice: with scalar loads (in contact_kernel.cpp) and with gathers.
gathers="-mtune-ctrl=use_gather_2parts,use_gather_4parts,use_gather"
[[ $cxx_flags == *use_gather* ]] || gathers=""   # as src/engine/CMakeLists.txt: native GCC builds only
entries=(
  "src/engine/contact_kernel.cpp src/engine/contact_kernel.cpp"
  "src/engine/contact_kernel.cpp src/engine/detail/pair_loop.hpp"
  "src/engine/pair_loop_gathers.cpp src/engine/detail/pair_loop.hpp $gathers"
  "src/engine/force_sum.cpp src/engine/force_sum.cpp"
  "src/engine/integrator.cpp src/engine/integrator.cpp"
)
for entry in "${entries[@]}"; do
  read -r compiled source extra <<<"$entry"
  echo
  echo "$source${extra:+ (built in $compiled with $extra)}"
  [[ $compiled != "$source" && -z $extra ]] && echo "(as included by $compiled)"
  # shellcheck disable=SC2154  # `compile` is assigned by the eval above
  summary=$("${compile[@]}" ${extra:+"$extra"} -fopt-info-vec-optimized -fopt-info-vec-missed \
    -c "$compiled" -o /dev/null 2>&1 | sed "s@^$PWD/@@" |
    awk -v src="$source" '
      # Only the messages about this file, not the inlined library headers.
      index($0, src ":") != 1 { next }
      {
        split($0, where, ":"); line = where[2] + 0
      }
      /optimized: loop vectorized using/ {
        match($0, /using [0-9]+ byte/); bytes = substr($0, RSTART + 6, RLENGTH - 11)
        if (!((line, bytes) in seen)) {
          seen[line, bytes] = 1
          sizes[line] = sizes[line] (sizes[line] ? ", " : "") bytes
        }
        loops[line] = 1; next
      }
      /missed: couldn.t vectorize loop/ { pending = line; loops[line] = 1; next }
      /missed: not vectorized:/ && pending {
        if (!(pending in reason)) {
          r = $0; sub(/.*not vectorized: /, "", r); reason[pending] = substr(r, 1, 60)
        }
        pending = 0; next
      }
      /gather/ { ++gathers } /scatter/ { ++scatters }
      END {
        for (l in loops)
          print l "|" (l in sizes ? "VECTORISED (" sizes[l] " byte vectors)" \
                                 : "not vectorised: " (l in reason ? reason[l] : "?"))
        if (gathers + scatters)
          printf "%d|gather/scatter statements in the vectorised code: %d gathers, %d scatters\n", \
                 1e8, gathers, scatters
      }' |
    sort -n -t'|' -k1,1 |
    while IFS='|' read -r line status; do
      if ((line == 100000000)); then echo "  $status"; continue; fi
      text=$(sed -n "${line}p" "$source" | sed 's/^ *//')
      printf '  line %4d  %-46.46s  %s\n' "$line" "$text" "$status"
    done)
  # With the loop and SLP vectorisers off (the scalar build) GCC says nothing.
  echo "${summary:-  no message: the vectoriser did not run on this file}"
done
echo
echo "Several byte sizes on one line: the main loop uses the widest, the epilogue the others."
