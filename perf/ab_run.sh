#!/usr/bin/env bash
# A/B of two vibrotriax binaries on whole runs, outputs and all (what a
# user waits for, where perf/ab_step.sh times the step alone): each binary runs
# CONFIG into a scratch directory in alternating processes (A B A B ...),
# one thread, and keeps its fastest wall time. Prints both and B/A (above
# 1: B slower), with the particle-steps per second of each.
#
#   perf/ab_run.sh OLD_BINARY NEW_BINARY [CONFIG] [--processes P] [-- run args]
#
# CONFIG defaults to configs/paper.toml (the reference). Check the load
# first (uptime): a neighbour's work lands on one process, which the
# fastest-of filter absorbs only in part.
set -euo pipefail
cd "$(dirname "$0")/.."
usage="usage: perf/ab_run.sh OLD_BINARY NEW_BINARY [CONFIG] [--processes P] [-- run args]"
a=${1:?$usage}
b=${2:?$usage}
shift 2
config=configs/paper.toml
[[ ${1:-} == *.toml ]] && { config=$1; shift; }
processes=5
extra=()
while (($#)); do
  case $1 in
    --processes) processes=$2; shift ;;
    --) shift; extra=("$@"); break ;;
    *) echo "perf/ab_run.sh: unknown option $1 ($usage)" >&2; exit 2 ;;
  esac
  shift
done
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
echo "A = $a"
echo "B = $b"
echo "config = $config ${extra[*]}"
echo "$(uptime)"
best_a='' best_b='' psteps=''
for ((p = 1; p <= processes; p++)); do
  for side in a b; do
    binary=$a; [[ $side == b ]] && binary=$b
    rm -rf "$scratch/out"
    t0=$EPOCHREALTIME
    "$binary" run "$config" --out "$scratch/out" --quiet --threads 1 "${extra[@]}" >/dev/null
    t=$(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.3f", b - a }')
    psteps=$(/usr/bin/python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(s["total_steps"] * s["particles"])' "$scratch/out/summary.json")
    echo "  process $p $side: $t s"
    if [[ $side == a ]]; then
      [[ -z $best_a ]] || awk -v x="$t" -v y="$best_a" 'BEGIN { exit !(x < y) }' && best_a=$t
    else
      [[ -z $best_b ]] || awk -v x="$t" -v y="$best_b" 'BEGIN { exit !(x < y) }' && best_b=$t
    fi
  done
done
awk -v a="$best_a" -v b="$best_b" -v n="$psteps" 'BEGIN {
  printf "fastest: A %.3f s (%.3g particle-steps/s), B %.3f s (%.3g), B/A %.4f (%+.1f %%)\n",
         a, n / a, b, n / b, b / a, 100 * (b / a - 1) }'
