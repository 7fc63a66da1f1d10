#!/usr/bin/env bash
# Soak benchmark: a long vibration phase with periodic checkpoints, watching
# that resident memory and the time per step stay flat. Not part of the test
# suite (10^6 steps take minutes).
#
#   perf/soak.sh                      # 10^6 vibration steps of configs/small.toml
#   perf/soak.sh --steps 100000       # a quick one
#   perf/soak.sh --config configs/paper.toml --threads 2 --steps 200000
#
# Options: --steps N (default 1000000), --config FILE (default
# configs/small.toml), --threads T (default 1), --every K (checkpoint every K
# steps, default 20000), --build DIR (default build; built if missing),
# --out DIR (default runs/soak), --interval S (RSS sampling period, default
# 0.5 s), --limit PCT (allowed growth, default 1).
#
# How: the config is run once to point A (cached in OUT/base); then
# `vibrotriax run --from-checkpoint OUT/base/checkpoints/point-A.h5` with
# vibration.duration = N dt and `--checkpoint-every Ksteps`, keeping every
# checkpoint. While it runs, VmRSS is read from /proc/PID/status every
# interval; the time per step comes from the modification times of the
# consecutive checkpoints step-<s>.h5 (K steps each, checkpoint write
# included). Growth = (last quarter - first quarter) / first quarter: for
# RSS (after the first checkpoint, i.e. once every buffer exists) the
# quarters' medians; for the time per step the quarters' own time per step,
# their wall time over their steps. File times have the kernel tick's
# resolution (4 ms here, 2.5 % of a 20,000-step interval of the small
# config), so the median of single intervals moved by 1-2 % between runs of
# the same code; over a quarter's dozen intervals the tick is 0.2 %.
# Both must stay under --limit percent; the script exits 1 otherwise.
# Also reported, not judged: RssAnon (the heap and stacks; the rest of VmRSS
# is ~13 MiB of mapped libraries) by the same rule, and the trend of VmRSS
# in MiB per 10^6 steps (median slope between all pairs of samples after the
# first checkpoint, so that one sample taken during a checkpoint write does
# not move it), which shows a steady creep that a run too short for the
# quarters would still pass.
# Results: OUT/soak-report.txt, OUT/rss.tsv (seconds, VmRSS kB, RssAnon kB),
# OUT/steps.tsv.
set -euo pipefail
cd "$(dirname "$0")/.."

steps=1000000
config=configs/small.toml
threads=1
every=20000
build=build
out=runs/soak
interval=0.5
limit=1
while (($#)); do
  case $1 in
    --steps) steps=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --every) every=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --interval) interval=$2; shift 2 ;;
    --limit) limit=$2; shift 2 ;;
    -h|--help) sed -n '2,34p' "$0"; exit 0 ;;
    *) echo "soak: unknown option $1" >&2; exit 2 ;;
  esac
done
if ((steps < 4 * every)); then
  echo "soak: --steps must be at least 4 x --every ($every) to compare quarters" >&2
  exit 2
fi

cli=$build/vibrotriax
if [[ ! -x $cli ]]; then
  BUILD_DIR=$build ./scripts/build.sh
fi

base=$out/base
point_a=$base/checkpoints/point-A.h5
if [[ ! -f $point_a ]] || ! "$cli" inspect "$point_a" >/dev/null 2>&1; then
  echo "soak: running $config to point A into $base"
  rm -rf "$base"
  "$cli" run "$config" --out "$base" --quiet --threads "$threads" --checkpoint-every never
fi
dt=$(python3 -c "import json,sys; print(repr(json.load(open(sys.argv[1]))['dt']))" "$base/summary.json")
duration=$(python3 -c "import sys; print(repr((int(sys.argv[1]) + 0.5) * float(sys.argv[2])))" "$steps" "$dt")

soak=$out/run
rm -rf "$soak"
mkdir -p "$out"
echo "soak: $steps vibration steps (duration $duration s, dt $dt s), checkpoint every $every steps, $threads thread(s)"
start=$(date +%s.%N)
"$cli" run --from-checkpoint "$point_a" --out "$soak" --quiet --threads "$threads" \
  --set "vibration.duration=$duration" --checkpoint-every "${every}steps" --keep 1000000 \
  >"$out/run.out" 2>"$out/run.err" &
pid=$!
: >"$out/rss.tsv"
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ {r = $2} /^RssAnon:/ {a = $2} END {if (r) print r "\t" a}' \
    "/proc/$pid/status" 2>/dev/null || true)
  [[ -n $rss ]] && printf '%s\t%s\n' "$(date +%s.%N)" "$rss" >>"$out/rss.tsv"
  sleep "$interval"
done
status=0
wait "$pid" || status=$?
end=$(date +%s.%N)
if ((status != 0)); then
  echo "soak: the run failed (exit $status):" >&2
  cat "$out/run.err" >&2
  exit 1
fi

# step-<s>.h5 modification times, nanoseconds.
for f in "$soak"/checkpoints/step-*.h5; do
  s=${f##*/step-}
  s=${s%.h5}
  printf '%d\t%s\n' "$((10#$s))" "$(stat -c %.9Y "$f")"
done | sort -n >"$out/steps.tsv"

python3 - "$out" "$start" "$end" "$steps" "$every" "$limit" "$threads" "$config" <<'EOF'
import statistics, sys
out, start, end, steps, every, limit, threads, config = sys.argv[1:]
start, end, steps, every, limit = float(start), float(end), int(steps), int(every), float(limit)

def quarters(values):
    q = max(1, len(values) // 4)
    first, last = statistics.median(values[:q]), statistics.median(values[-q:])
    return first, last, 100.0 * (last - first) / first

def trend(points):
    # Median of the slopes between all pairs of points (Theil-Sen).
    slopes = sorted((y1 - y0) / (x1 - x0) for i, (x0, y0) in enumerate(points)
                    for x1, y1 in points[i + 1:] if x1 > x0)
    return statistics.median(slopes) if slopes else 0.0

marks = [tuple(map(float, l.split())) for l in open(f"{out}/steps.tsv") if l.strip()]
rss = [tuple(map(float, l.split())) for l in open(f"{out}/rss.tsv") if l.strip()]
per_step = [(t1 - t0) / (s1 - s0) for (s0, t0), (s1, t1) in zip(marks, marks[1:])]
warm = marks[0][1] if marks else start
after = [r for r in rss if r[0] >= warm] or rss
r0, r1, rg = quarters([r[1] for r in after])
has_anon = all(len(r) == 3 and r[2] > 0 for r in after)  # RssAnon: Linux >= 4.5
a0, a1, ag = quarters([r[2] for r in after]) if has_anon else (0.0, 0.0, 0.0)
# A quarter's time per step: its first to its last checkpoint.
q = max(1, (len(marks) - 1) // 4)
def rate(part):
    (s0, m0), (s1, m1) = part[0], part[-1]
    return (m1 - m0) / (s1 - s0)
t0, t1 = rate(marks[:q + 1]), rate(marks[-q - 1:])
tg = 100.0 * (t1 - t0) / t0
# The step of each sample between the first and the last checkpoint, by
# linear interpolation between the checkpoints' times.
def step_at(t):
    for (s0, m0), (s1, m1) in zip(marks, marks[1:]):
        if m0 <= t <= m1:
            return s0 + (t - m0) * (s1 - s0) / (m1 - m0)
    return None
stepped = [(step_at(r[0]), r[1]) for r in after if step_at(r[0]) is not None]
slope = trend(stepped) * 1e6 / 1024  # MiB per 10^6 steps
ok = rg < limit and tg < limit
lines = [
    f"soak: {config}, {steps} vibration steps, {threads} thread(s), checkpoint every {every} steps",
    f"  wall time            {end - start:.1f} s ({len(marks)} periodic checkpoints, {len(rss)} RSS samples)",
    f"  resident memory      first quarter {r0 / 1024:.1f} MiB, last quarter {r1 / 1024:.1f} MiB, "
    f"growth {rg:+.2f} %  (min {min(r[1] for r in after) / 1024:.1f}, "
    f"max {max(r[1] for r in after) / 1024:.1f} MiB)",
    *([f"  of which anonymous   first quarter {a0 / 1024:.1f} MiB, last quarter {a1 / 1024:.1f} MiB, "
       f"growth {ag:+.2f} %"] if has_anon else []),
    f"  memory trend         {slope:+.3f} MiB per 10^6 steps",
    f"  time per step        first quarter {1e6 * t0:.3f} us, last quarter {1e6 * t1:.3f} us, "
    f"growth {tg:+.2f} %  (min {1e6 * min(per_step):.2f}, max {1e6 * max(per_step):.2f} us "
    f"over {len(per_step)} intervals of {every} steps)",
    f"  verdict              {'FLAT' if ok else 'NOT FLAT'} (limit {limit:g} %)",
]
report = "\n".join(lines)
print(report)
open(f"{out}/soak-report.txt", "w").write(report + "\n")
sys.exit(0 if ok else 1)
EOF
