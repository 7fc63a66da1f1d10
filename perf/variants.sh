#!/usr/bin/env bash
# The cost of a particle-step in variants of the model against the first
# one's, on the lattice workload (every neighbour in contact, so every slot
# pays for the variant) at each size and on the reference workload (the
# reference specimen vibrating from point A, each variant's own point A).
# The variants are timed in turns, round after round, so that a slow moment
# of the machine falls on all of them; each is the fastest of its rounds.
# Prints a Markdown table: particle-steps per second and the ratio of each
# variant's ns per particle-step to the first's at that size.
#
#   perf/variants.sh [--binary build/vibrotriax] [--rounds 3] [--threads 1]
#                    [--sizes "1000 10000 100000"] NAME[:BENCH_OPTIONS] ...
#
# e.g. perf/variants.sh walls "periodic:--set cell.boundary=periodic".
# Check the machine is otherwise idle first (uptime).
set -euo pipefail
cd "$(dirname "$0")/.."
binary=build/vibrotriax rounds=3 threads=1 sizes="1000 10000 100000"
while (($#)); do
  case $1 in
    --binary) binary=$2; shift ;;
    --rounds) rounds=$2; shift ;;
    --threads) threads=$2; shift ;;
    --sizes) sizes=$2; shift ;;
    --*) echo "perf/variants.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
  shift
done
(($# >= 2)) || { echo "usage: perf/variants.sh [options] BASE[:OPTIONS] VARIANT[:OPTIONS] ..." >&2; exit 2; }
[[ -x $binary ]] || ./scripts/build.sh vibrotriax
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

names=() options=()
for v in "$@"; do
  names+=("${v%%:*}")
  [[ $v == *:* ]] && options+=("${v#*:}") || options+=("")
done
workloads=()
for n in $sizes; do workloads+=("lattice $n"); done
workloads+=("reference")
workload_options() {
  case $1 in
    lattice) echo --particles "$2" --steps $((6000000 / $2 + 200)) --warmup 50 ;;
    reference) echo --workload reference --steps 3000 --warmup 100 ;;
  esac
}

echo "perf/variants.sh: $(date -u +%Y-%m-%d) $(git rev-parse --short HEAD 2>/dev/null || echo '?'), $threads thread(s), $rounds rounds; load $(cut -d' ' -f1-3 /proc/loadavg)"
for ((round = 0; round < rounds; round++)); do
  for w in "${workloads[@]}"; do
    for k in "${!names[@]}"; do
      # shellcheck disable=SC2086
      "$binary" bench $(workload_options $w) ${options[$k]} --threads "$threads" \
        --json "$scratch/${w// /-}.${names[$k]}.$round.json" >/dev/null
    done
  done
done
/usr/bin/python3 - "$scratch" "${names[@]}" <<'PY'
import json, sys, glob, os
scratch, names = sys.argv[1], sys.argv[2:]
workloads = sorted({os.path.basename(f).split(".")[0] for f in glob.glob(os.path.join(scratch, "*.json"))},
                   key=lambda w: (w == "reference", int(w.split("-")[1]) if "-" in w else 0))
print()
print("| workload | N | " + " | ".join(f"{v} (p-steps/s)" for v in names) + " | " +
      " | ".join(f"{v} / {names[0]}" for v in names[1:]) + " |")
print("|---" * (2 + 2 * len(names) - 1) + "|")
for w in workloads:
    best = {}
    for v in names:
        runs = [json.load(open(f)) for f in glob.glob(os.path.join(scratch, f"{w}.{v}.*.json"))]
        best[v] = max(r["particle_steps_per_second"] for r in runs)
        n = runs[0]["particles"]
    row = [w.split("-")[0], str(n)] + [f"{best[v]:.3g}" for v in names]
    row += [f"{best[names[0]] / best[v]:.2f}" for v in names[1:]]
    print("| " + " | ".join(row) + " |")
PY
