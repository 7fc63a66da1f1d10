#!/usr/bin/env bash
# The cost of a particle-step with each contact law against the linear
# law's, on the lattice workload (every neighbour in contact, so every slot
# pays for its law) at 10^3, 10^4 and 10^5 spheres and on the reference
# workload (the reference specimen vibrating from point A, each law's own
# point A). The laws are timed in turns, round after round, so that a slow
# moment of the machine falls on all of them; each is the fastest of its
# rounds. Prints a Markdown table: particle-steps per second and the ratio
# of each law's ns per particle-step to the linear law's at that size.
#
#   perf/contact_laws.sh [--binary build/vibrotriax] [--rounds 3] [--threads 1]
#
# Check the machine is otherwise idle first (uptime).
set -euo pipefail
cd "$(dirname "$0")/.."
binary=build/vibrotriax rounds=3 threads=1
while (($#)); do
  case $1 in
    --binary) binary=$2; shift ;;
    --rounds) rounds=$2; shift ;;
    --threads) threads=$2; shift ;;
    *) echo "perf/contact_laws.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[[ -x $binary ]] || ./scripts/build.sh vibrotriax
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

laws=(linear hertz_mindlin rolling hertz_rolling)
sets() {  # the --set options of a law
  case $1 in
    linear) ;;
    hertz_mindlin) echo --set particles.contact_law=hertz_mindlin --set particles.restitution=0.37 ;;
    rolling) echo --set particles.rolling_friction=0.1 ;;
    hertz_rolling) echo --set particles.contact_law=hertz_mindlin --set particles.restitution=0.37 \
      --set particles.rolling_friction=0.1 ;;
  esac
}
# A workload's bench options: the lattice at N, or the reference.
workloads=("lattice 1000" "lattice 10000" "lattice 100000" "reference")
options() {
  case $1 in
    lattice) echo --particles "$2" --steps $((6000000 / $2 + 200)) --warmup 50 ;;
    reference) echo --workload reference --steps 3000 --warmup 100 ;;
  esac
}

echo "perf/contact_laws.sh: $(date -u +%Y-%m-%d) $(git rev-parse --short HEAD 2>/dev/null || echo '?'), $threads thread(s), $rounds rounds; load $(cut -d' ' -f1-3 /proc/loadavg)"
for ((round = 0; round < rounds; round++)); do
  for w in "${workloads[@]}"; do
    # shellcheck disable=SC2086
    for law in "${laws[@]}"; do
      "$binary" bench $(options $w) $(sets "$law") --threads "$threads" \
        --json "$scratch/${w// /-}.$law.$round.json" >/dev/null
    done
  done
done
/usr/bin/python3 - "$scratch" "$rounds" "${laws[@]}" <<'PY'
import json, sys, glob, os
scratch, rounds, laws = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
print()
print("| workload | N | " + " | ".join(f"{l} (p-steps/s)" for l in laws) + " | " +
      " | ".join(f"{l} / linear" for l in laws[1:]) + " |")
print("|---" * (2 + 2 * len(laws) - 1) + "|")
for w in ["lattice-1000", "lattice-10000", "lattice-100000", "reference"]:
    best = {}
    for law in laws:
        runs = [json.load(open(f)) for f in glob.glob(os.path.join(scratch, f"{w}.{law}.*.json"))]
        best[law] = max(r["particle_steps_per_second"] for r in runs)
        n = runs[0]["particles"]
    row = [w.split("-")[0], str(n)] + [f"{best[l]:.3g}" for l in laws]
    row += [f"{best['linear'] / best[l]:.2f}" for l in laws[1:]]
    print("| " + " | ".join(row) + " |")
PY
