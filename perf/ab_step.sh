#!/usr/bin/env bash
# A/B of two vibrotriax binaries on the same workloads, in one script, so
# that both see the same machine: for each case the two run in alternating
# processes (A B A B ...), each process keeping the fastest of its repeats,
# and each binary the fastest of its processes. Prints particle-steps/s of
# both and the ratio B/A (above 1: B faster).
#
#   perf/ab_step.sh OLD_BINARY NEW_BINARY [--quick] [--threads N] [--processes P]
#
# The reference workload's point A is prepared once per binary (its cache key
# holds the source revision) and then loaded. Check the load first (uptime):
# on a shared machine a case can lose a process to a neighbour, which the
# alternation and the fastest-of filter absorb only in part.
set -euo pipefail
cd "$(dirname "$0")/.."
a=${1:?usage: perf/ab_step.sh OLD_BINARY NEW_BINARY [--quick] [--threads N] [--processes P]}
b=${2:?usage: perf/ab_step.sh OLD_BINARY NEW_BINARY [--quick] [--threads N] [--processes P]}
shift 2
quick=0 threads=1 processes=5
while (($#)); do
  case $1 in
    --quick) quick=1 ;;
    --threads) threads=$2; shift ;;
    --processes) processes=$2; shift ;;
    *) echo "perf/ab_step.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
cases=("lattice 1000 10000" "lattice 10000 1000" "reference 1200 3000")
((quick)) || cases+=("lattice 100000 100" "lattice 1000000 10")
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
speed() { /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["particle_steps_per_second"])' "$1"; }
echo "A = $a"
echo "B = $b"
echo "$(uptime)"
printf '%-22s %12s %12s %8s\n' case "A p-steps/s" "B p-steps/s" "B/A"
for c in "${cases[@]}"; do
  read -r workload particles steps <<<"$c"
  size=(--particles "$particles")
  [[ $workload == reference ]] && size=()
  best_a=0 best_b=0
  for ((p = 1; p <= processes; p++)); do
    for side in a b; do
      binary=$a
      [[ $side == b ]] && binary=$b
      "$binary" bench --workload "$workload" "${size[@]}" --steps "$steps" \
        --warmup $((steps / 10 > 5 ? steps / 10 : 5)) --repeat 3 --threads "$threads" \
        --json "$scratch/$side.json" >/dev/null
      s=$(speed "$scratch/$side.json")
      if [[ $side == a ]]; then
        best_a=$(/usr/bin/python3 -c "print(max($best_a, $s))")
      else
        best_b=$(/usr/bin/python3 -c "print(max($best_b, $s))")
      fi
    done
  done
  printf '%-22s %12.4g %12.4g %8.3f\n' "$workload $particles" "$best_a" "$best_b" \
    "$(/usr/bin/python3 -c "print($best_b / $best_a)")"
done
