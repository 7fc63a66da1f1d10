#!/usr/bin/env bash
# The reference protocol in Yade and in vibrotriax's Yade mode, side by side
# (docs/yade.md, "The whole protocol"). Debian's yade runs perf/yade_protocol.py
# (Yade's own engines, its staged caps) on makeCloud packings of 1200 spheres;
# vibrotriax runs configs/yade-compatible.toml on the very packing each Yade
# run wrote. Seeds 1-3, NewtonIntegrator damping 0 and 0.2 (local_damping);
# and on seed 1 both codes again with one sphere moved by -2, -1, +1 and +2
# ulps, so that each code's chaotic spread on one packing is measured beside
# the difference between the codes. Prints a Markdown table of the porosity
# and coordination at the end of compaction, phi_A, phi_B and delta_phi, and
# each code's mean and standard deviation over the five runs of seed 1.
#
#   perf/vs_yade_protocol.sh [--out DIR (runs/vs-yade-protocol)] [--jobs 2] [--n 1200]
#
# Takes about 3 minutes of Yade per run at 1200 spheres (28 runs of each
# code: some 40 minutes on two cores). Not a timing benchmark.
set -euo pipefail
cd "$(dirname "$0")/.."
out=runs/vs-yade-protocol jobs=2 n=1200
while (($#)); do
  case $1 in
    --out) out=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    --n) n=$2; shift ;;
    *) echo "perf/vs_yade_protocol.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
command -v yade >/dev/null || { echo "perf/vs_yade_protocol.sh: no yade (scripts/install-yade.sh)" >&2; exit 1; }
[[ -x build/vibrotriax ]] || ./scripts/build.sh vibrotriax
mkdir -p "$out"
root=$(pwd)

# One case: NAME SEED DAMPING ULPS. Yade first (it writes the packing), then
# vibrotriax on that packing; a failure is recorded, not fatal.
run_case() {
  local name=$1 seed=$2 damping=$3 ulps=$4 dir=$out/$1
  mkdir -p "$dir"
  env -u DISPLAY yade -n -x "$root/perf/yade_protocol.py" --out "$dir/yade" --n "$n" --seed "$seed" \
    --damping "$damping" --perturb-ulp "$ulps" </dev/null >"$dir/yade.log" 2>&1 || echo "$name: yade failed" >&2
  [[ -f $dir/yade/packing.csv ]] || return 0
  build/vibrotriax run configs/yade-compatible.toml --out "$dir/vt" --force --quiet --threads 1 \
    --set particles.count="$n" --set "particles.initial_file=\"$dir/yade/packing.csv\"" \
    --set integrator.local_damping="$damping" >"$dir/vt.log" 2>&1 || echo "$name: vibrotriax failed" >&2
}
export -f run_case
export out n root

cases=()
for damping in 0 0.2; do
  for seed in 1 2 3; do cases+=("seed$seed-d$damping $seed $damping 0"); done
  for ulps in -2 -1 1 2; do cases+=("seed1-d$damping-ulp$ulps 1 $damping $ulps"); done
done
printf '%s\n' "${cases[@]}" | xargs -P "$jobs" -L 1 bash -c 'run_case "$@"' _

/usr/bin/python3 - "$out" <<'PY'
import glob, json, math, os, statistics, sys
import h5py, numpy as np

out = sys.argv[1]

def ours(d):
    """End of compaction from the series row at the stage's end, points A and B from the summary."""
    s = json.load(open(os.path.join(d, "summary.json")))
    with h5py.File(os.path.join(d, "results.h5"), "r") as f:
        phase = f["series/phase"][:]
        last = np.nonzero(phase == 1)[0][-1]
        porosity = float(f["series/porosity"][last])
        coordination = float(f["series/coordination_number"][last])
    return {"porosity": porosity, "coordination": coordination, "phi_A": s["phi_A_deg"],
            "phi_B": s["phi_B_deg"], "delta_phi": s["delta_phi_deg"]}

def yade(d):
    r = json.load(open(os.path.join(d, "result.json")))
    e = r["end_of_compaction"]
    return {"porosity": e["porosity"], "coordination": e["coordination"], "phi_A": r["phi_A_deg"],
            "phi_B": r["phi_B_deg"], "delta_phi": r["delta_phi_deg"]}

rows, spread = [], {}
keys = ["porosity", "coordination", "phi_A", "phi_B", "delta_phi"]
for case in sorted(os.listdir(out)):
    d = os.path.join(out, case)
    if not os.path.isdir(d):
        continue
    got = {}
    for code, read, sub in (("Yade", yade, "yade"), ("vibrotriax", ours, "vt")):
        try:
            got[code] = read(os.path.join(d, sub))
        except (OSError, KeyError, IndexError, ValueError):
            got[code] = None
    rows.append((case, got))
    damping = case.split("-")[1]
    if case.startswith("seed1-"):
        for code, v in got.items():
            if v:
                spread.setdefault((damping, code), []).append(v)

fmt = lambda v, k: ("%.4f" % v[k] if k == "porosity" else "%.2f" % v[k]) if v else "failed"
print("| case | code | porosity | coordination | phi_A (deg) | phi_B (deg) | delta_phi (deg) |")
print("|---|---|---|---|---|---|---|")
for case, got in rows:
    if "ulp" in case:
        continue
    for code in ("Yade", "vibrotriax"):
        print("| %s | %s | %s |" % (case, code, " | ".join(fmt(got[code], k) for k in keys)))
print()
print("Seed 1 and its four perturbations (1 and 2 ulps of one sphere), mean +- standard deviation:")
print()
print("| damping | code | runs | porosity | coordination | phi_A (deg) | phi_B (deg) | delta_phi (deg) |")
print("|---|---|---|---|---|---|---|---|")
for (damping, code), values in sorted(spread.items()):
    cells = []
    for k in keys:
        xs = [v[k] for v in values]
        sd = statistics.stdev(xs) if len(xs) > 1 else float("nan")
        cells.append(("%.4f +- %.4f" if k == "porosity" else "%.2f +- %.2f") % (statistics.mean(xs), sd))
    print("| %s | %s | %d | %s |" % (damping[1:], code, len(values), " | ".join(cells)))
PY
