#!/usr/bin/env bash
# How the whole protocol grows with the sample: configs/paper.toml at several
# particle counts with cell.size = "auto" (every cloud at the reference's
# initial solid fraction), one run each in this script, and per phase the
# steps, the simulated and the wall time, the particle-steps per second and
# the exponent b of wall ~ N^b against the first count. A benchmark, not a
# test: check the load first (uptime); the table goes into README.
#
#   perf/protocol_scale.sh [--counts "1200 10000 100000"] [--threads T] [--out DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
counts="1200 10000 100000" threads=2 out=""
while (($#)); do
  case $1 in
    --counts) counts=$2; shift ;;
    --threads) threads=$2; shift ;;
    --out) out=$2; shift ;;
    *) echo "perf/protocol_scale.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
bin=${VIBROTRIAX:-build/vibrotriax}
[[ -x $bin ]] || { echo "perf/protocol_scale.sh: no $bin (scripts/build.sh, or set VIBROTRIAX)" >&2; exit 2; }
if [[ -z $out ]]; then
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi
echo "$(uptime)"
echo "$bin, $threads threads, configs/paper.toml with cell.size = \"auto\""
for n in $counts; do
  "$bin" run configs/paper.toml --out "$out/n$n" --threads "$threads" --quiet \
         --set particles.count="$n" --set 'cell.size="auto"' --checkpoint-every 100000h >/dev/null
done
/usr/bin/python3 - "$out" $counts <<'PY'
import json, math, sys
out, counts = sys.argv[1], [int(n) for n in sys.argv[2:]]
runs = {n: json.load(open(f"{out}/n{n}/summary.json")) for n in counts}
stages = [s for s in runs[counts[0]]["stages"]]
print(f"{'N':>8} {'phase':<12} {'steps':>9} {'sim s':>8} {'wall s':>9} {'p-steps/s':>10} {'b (wall~N^b)':>12}")
for n in counts:
    s = runs[n]
    for name in stages + ["total"]:
        st = s["stages"][name] if name != "total" else {
            "steps": s["total_steps"], "sim_seconds": sum(x["sim_seconds"] for x in s["stages"].values()),
            "wall_seconds": s["wall_seconds"]}
        base = runs[counts[0]]
        b_st = base["stages"][name] if name != "total" else {"wall_seconds": base["wall_seconds"]}
        b = (math.log(st["wall_seconds"] / b_st["wall_seconds"]) / math.log(n / counts[0])
             if n != counts[0] else float("nan"))
        rate = n * st["steps"] / st["wall_seconds"] if st["wall_seconds"] > 0 else float("nan")
        print(f"{n:>8} {name:<12} {st['steps']:>9} {st['sim_seconds']:>8.3f} {st['wall_seconds']:>9.2f} "
              f"{rate:>10.3g} {b:>12.2f}")
PY
