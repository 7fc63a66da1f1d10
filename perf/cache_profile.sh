#!/usr/bin/env bash
# Where the step waits, without hardware counters: valgrind's cachegrind
# simulates this CPU's caches (Zen 5: 32 KiB L1i, 48 KiB 12-way L1d, and as
# the last level either the 1 MiB L2 or the 32 MiB L3 of a CCD) on the
# lattice workload at 10^3 to 10^6 spheres, one thread. Each size runs twice
# with different step counts and the two profiles are subtracted, which
# leaves the steps alone (no set-up, no neighbour build at the start). Prints
# instructions and cache-line misses per particle-step, in total and for the
# functions that miss most: a miss at the last level is a line from the
# next level up (from memory, for the L3).
#
#   perf/cache_profile.sh [--last-level l3|l2] [--sizes "1000 10000 100000 1000000"] [--out DIR]
#
# Debian's valgrind 3.19 cannot decode AVX-512, so this builds build-avx2/
# (-march=x86-64-v3, -g) and profiles that. 10^6 takes about 10 minutes.
# Counts, not times: the load of the machine does not change them.
set -euo pipefail
cd "$(dirname "$0")/.."
last=l3 sizes="1000 10000 100000 1000000" out=$(mktemp -d)
while (($#)); do
  case $1 in
    --last-level) last=$2; shift ;;
    --sizes) sizes=$2; shift ;;
    --out) out=$2; shift ;;
    *) echo "perf/cache_profile.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
command -v valgrind >/dev/null || ./scripts/apt-install.sh perf/cache_profile.sh valgrind
case $last in
  l3) ll=33554432,16,64 ;;
  l2) ll=1048576,16,64 ;;
  *) echo "perf/cache_profile.sh: --last-level is l3 or l2" >&2; exit 2 ;;
esac
if [[ ! -x build-avx2/vibrotriax ]]; then
  cmake -S . -B build-avx2 -DCMAKE_BUILD_TYPE=Release -DVIBROTRIAX_NATIVE=OFF \
    "-DCMAKE_CXX_FLAGS=-march=x86-64-v3 -g" -DVIBROTRIAX_TESTS=OFF >/dev/null
  cmake --build build-avx2 -j"$(nproc)" --target vibrotriax >/dev/null
fi
mkdir -p "$out"
# The waiting policy set here: under valgrind the binary's own re-execution
# (base/wait_policy) would run natively.
export GOMP_SPINCOUNT=1000 OMP_NUM_THREADS=1
profile() {  # N STEPS
  valgrind --tool=cachegrind --cache-sim=yes --I1=32768,8,64 --D1=49152,12,64 --LL="$ll" \
    --cachegrind-out-file="$out/cg.$1.$2" build-avx2/vibrotriax bench --workload lattice \
    --particles "$1" --steps "$2" --threads 1 --json "$out/bench.$1.$2.json" >/dev/null 2>&1
}
for n in $sizes; do
  # Enough steps that the difference is some million particle-steps.
  more=$(( n >= 1000000 ? 3 : n >= 100000 ? 12 : n >= 10000 ? 25 : 110 ))
  fewer=$(( n >= 1000000 ? 1 : n >= 100000 ? 2 : n >= 10000 ? 5 : 10 ))
  profile "$n" "$fewer"
  profile "$n" "$more"
done
/usr/bin/python3 - "$out" "$last" $sizes <<'PY'
import json, re, sys
out, last, sizes = sys.argv[1], sys.argv[2], [int(s) for s in sys.argv[3:]]
EVENTS = ["Ir", "I1mr", "ILmr", "Dr", "D1mr", "DLmr", "Dw", "D1mw", "DLmw"]

def functions(path):
    found, fn = {}, None
    for line in open(path):
        if line.startswith("fn="):
            fn = line[3:].strip()
        elif fn and line[:1].isdigit():
            v = [int(x) for x in line.split()[1:]]
            acc = found.setdefault(fn, [0] * 9)
            for k, x in enumerate(v[:9]):
                acc[k] += x
    return found

def short(name):
    name = re.sub(r"^(void|double|bool|float|int) ", "", name.replace("(anonymous namespace)::", ""))
    return re.sub(r"[<(].*", "", name)

level = last.upper()
print("Lines per particle-step (64 B), last level %s; instructions per particle-step:" % level)
print()
print("| spheres | function | instructions | L1d read misses | L1d write misses | %s read misses | %s write misses |" % (level, level))
print("|---:|---|---:|---:|---:|---:|---:|")
for n in sizes:
    runs = sorted((int(p.split(".")[-2]), p) for p in
                  [f"{out}/bench.{n}.{s}.json" for s in ("1", "2", "3", "5", "10", "12", "25", "110")]
                  if __import__("os").path.exists(p))
    (few, few_json), (more, more_json) = runs[0], runs[-1]
    particles = json.load(open(more_json)).get("particles", n)
    steps = more - few
    a, b = functions(f"{out}/cg.{n}.{few}"), functions(f"{out}/cg.{n}.{more}")
    per = {f: [(b[f][k] - a.get(f, [0] * 9)[k]) / (steps * particles) for k in range(9)] for f in b}
    total = [sum(v[k] for v in per.values()) for k in range(9)]
    row = lambda name, v: print("| %d | %s | %.0f | %.2f | %.2f | %.2f | %.2f |" % (
        particles, name, v[0], v[4], v[7], v[5], v[8]))
    row("**the step**", total)
    for f, v in sorted(per.items(), key=lambda kv: -(kv[1][4] + kv[1][7]))[:5]:
        if v[4] + v[7] > 0.05:
            row(short(f), v)
PY
