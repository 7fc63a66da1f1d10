#!/usr/bin/env bash
# Builds the SIMD binary (build/, Release, -march=native) and a scalar one
# (build-scalar/, no -march, no auto-vectorisation), runs `vibrotriax bench`
# over the table of workloads, sizes and thread counts with both, and writes
# perf/results/: one JSON per case, table.md and cost_per_particle_step.png.
#   perf/run.sh           lattice 10^3..10^6 and reference, 1 and 2 threads
#   perf/run.sh --quick   lattice 10^3, 10^4 and reference, 1 thread (~2 min;
#                         less once the reference's point A is cached)
#   perf/run.sh --threads-list 1,2,4,8,16   these thread counts (with either
#                         form): table.md then adds the speedup and parallel
#                         efficiency over 1 thread per workload and N, with
#                         the serial fraction and barriers per step. Only as
#                         many as the machine has cores measure scaling.
set -euo pipefail
cd "$(dirname "$0")/.."

usage="usage: perf/run.sh [--quick] [--threads-list 1,2,4,...]"
quick=0 threads_list=""
while (($#)); do
  case $1 in
    --quick) quick=1 ;;
    --threads-list)
      threads_list=${2:?$usage}
      [[ $threads_list =~ ^[1-9][0-9]*(,[1-9][0-9]*)*$ ]] ||
        { echo "perf/run.sh: --threads-list wants counts like 1,2,4, got '$threads_list'" >&2; exit 2; }
      shift ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
  shift
done

# The code measured, named before this script writes its results (which are
# tracked files, and would make every run "dirty").
code=$(git describe --always --dirty 2>/dev/null || echo "not a git checkout")
./scripts/build.sh
# -fno-tree-vectorize is what one would try first; VIBROTRIAX_SCALAR adds the
# flags that also stop GCC from vectorising the `omp simd` loops.
cmake -S . -B build-scalar -DCMAKE_BUILD_TYPE=Release -DVIBROTRIAX_NATIVE=OFF \
  -DVIBROTRIAX_SCALAR=ON -DVIBROTRIAX_TESTS=OFF -DCMAKE_CXX_FLAGS=-fno-tree-vectorize >/dev/null
cmake --build build-scalar -j"$(nproc)" --target vibrotriax

results=perf/results
mkdir -p "$results"
rm -f "$results"/*.json

# Cases as "workload particles steps": each timed run about 1e7
# particle-steps (0.5-2 s at 50-200 ns per particle-step), and the fastest
# kept (below): other processes on a shared machine steal time at random, and
# short runs give more chances of an undisturbed one. Fewer steps at 10^6,
# where building the lattice alone takes seconds. The reference specimen's
# point A (compaction and shear, ~6 s) is prepared by the first reference
# bench only and cached in $XDG_CACHE_HOME/vibrotriax (or ~/.cache/vibrotriax;
# `bench --cache DIR` elsewhere): the scalar build, the 2-thread rows and later
# runs of this script load it in well under a second, and all of them time the
# very same state. The cache file is keyed by the config hash, the code
# version, the source revision and the checkpoint format; one that does not
# load is prepared again.
# Besides the noise within a process, this VM runs a whole process now and
# then in a slow mode (up to 1.6x slower in every repeat, about one process in
# three in some hours, none in others; cause not found): so each case runs in
# `processes` processes of `repeat` timed runs each, and the fastest run of
# all is kept.
repeat=3
processes=3

# fastest_of JSON COMMAND...: runs COMMAND --json in separate processes and
# keeps the JSON of the fastest, printing each process's speed.
fastest_of() {
  local json=$1 best=0 p
  shift
  for ((p = 1; p <= processes; p++)); do
    "$@" --json "$json.$p" | grep -E 'particle-steps/s|cpu/wall|point A|note:'
    local speed
    speed=$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["particle_steps_per_second"])' "$json.$p")
    if /usr/bin/python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) > float(sys.argv[2]) else 1)' "$speed" "$best"; then
      best=$speed
      mv "$json.$p" "$json"
    else
      rm -f "$json.$p"
    fi
  done
}
if ((quick)); then
  cases=("lattice 1000 10000" "lattice 10000 1000" "reference 1200 2000")
  thread_counts=(1)
else
  cases=("lattice 1000 10000" "lattice 10000 1000" "lattice 100000 100" "lattice 1000000 10"
         "reference 1200 3000")
  thread_counts=(1 2)
fi
[[ -n $threads_list ]] && IFS=, read -r -a thread_counts <<<"$threads_list"

# The two builds back to back on each case, so that both see the same load.
for threads in "${thread_counts[@]}"; do
  for c in "${cases[@]}"; do
    read -r workload particles steps <<<"$c"
    # Enough warm-up for the first neighbour build and the page faults.
    warmup=$((steps / 10 > 5 ? steps / 10 : 5))
    for build in simd scalar; do
      binary="build/vibrotriax"
      [[ $build == scalar ]] && binary="build-scalar/vibrotriax"
      # The scalar baseline is plain: no SIMD and, on the lattice, no
      # renumbering either (the reordering has its own table below).
      size_option=(--particles "$particles")
      [[ $build == scalar ]] && size_option+=(--reorder-every 0)
      [[ $workload == reference ]] && size_option=()
      json="$results/${build}_${workload}_${particles}_t${threads}.json"
      echo "== $build, $workload, N ~ $particles, $threads thread(s), $processes x $repeat x $steps steps"
      fastest_of "$json" "$binary" bench --workload "$workload" "${size_option[@]}" \
        --steps "$steps" --warmup "$warmup" --repeat "$repeat" --threads "$threads"
    done
  done
done

# What the spatial reordering buys: the lattice stored in random order (as a
# packing from a file would be), renumbered in cell order every 20 builds
# against never, SIMD build, 1 thread.
reorder_cases=("100000 100")
((quick)) || reorder_cases+=("1000000 10")
mkdir -p "$results/reorder"
rm -f "$results/reorder"/*.json
for c in "${reorder_cases[@]}"; do
  read -r particles steps <<<"$c"
  for every in 20 0; do
    echo "== reordering: shuffled lattice, N ~ $particles, renumbered every $every builds"
    fastest_of "$results/reorder/shuffled_${particles}_every${every}.json" \
      build/vibrotriax bench --particles "$particles" --shuffle --reorder-every "$every" \
      --steps "$steps" --warmup 5 --repeat "$repeat" --threads 1
  done
done

# The table and the figure, from the JSON files alone.
/usr/bin/python3 - "$results" "$(nproc)" "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)" \
  "$code" "$processes" <<'PY'
import glob, json, os, sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

results, cpus, cpu_model, code, processes = (sys.argv[1], sys.argv[2], sys.argv[3].strip(),
                                              sys.argv[4], sys.argv[5])
runs = []
for path in sorted(glob.glob(os.path.join(results, "*.json"))):
    with open(path) as f:
        run = json.load(f)
    run["build"] = os.path.basename(path).split("_")[0]
    runs.append(run)
by_key = {(r["workload"], r["particles"], r["threads"], r["build"]): r for r in runs}
order = sorted({k[:3] for k in by_key}, key=lambda k: (k[0] != "lattice", k[1], k[2]))
stages = ["neighbor_build", "contact_kernel", "sum_and_integration", "walls", "other"]

lines = [
    "# vibrotriax: cost per particle-step",
    "",
    f"Code {code}. {cpu_model}, {cpus} CPUs. simd = `build/` (-march=native); scalar = `build-scalar/` "
    "(no -march, auto-vectorisation off, and on the lattice no renumbering). Each row is the fastest of "
    f"{processes} processes x {max(r['repeat'] for r in runs)} timed runs. Stage shares are % of the timed wall "
    "time; *other* is time outside `advance_one_step` (protocol bookkeeping). cpu/wall "
    "near the thread count means the threads had their cores; when it is not, the "
    "CPU ns/particle-step (CPU seconds of all threads, so it includes barrier spinning) "
    "is the steadier figure at 1 thread.",
    "",
    "| workload | N | threads | build | particle-steps/s | ns/particle-step | SIMD/scalar "
    "| bytes/particle | neighbour % | contacts % | sum + integrate % | walls % | other % "
    "| barriers/step | serial % | cpu/wall | CPU ns/particle-step | SIMD/scalar (CPU) |",
    "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
]
for workload, n, threads in order:
    simd, scalar = by_key.get((workload, n, threads, "simd")), by_key.get((workload, n, threads, "scalar"))
    for build, r in (("simd", simd), ("scalar", scalar)):
        if r is None:
            continue
        cpu_ns = 1e9 * r["cpu_seconds"] / (r["particles"] * r["steps"])
        ratio = cpu_ratio = ""
        if build == "simd" and scalar is not None:
            ratio = f"{r['particle_steps_per_second'] / scalar['particle_steps_per_second']:.2f}"
            cpu_ratio = f"{scalar['cpu_seconds'] / scalar['steps'] / (r['cpu_seconds'] / r['steps']):.2f}"
        shares = [100.0 * r["stages"][s] / r["wall_seconds"] for s in stages]
        lines.append(
            f"| {workload} | {n} | {threads} | {build} | {r['particle_steps_per_second']:.3g} "
            f"| {r['ns_per_particle_step']:.1f} | {ratio} | {r['bytes_per_particle']:.0f} | "
            + " | ".join(f"{s:.1f}" for s in shares)
            + f" | {r['barriers_per_step']:.2f} | {100.0 * r['serial_fraction']:.2f}"
            + f" | {r['cpu_per_wall']:.2f} | {cpu_ns:.1f} | {cpu_ratio} |")
counts = sorted({r["threads"] for r in runs})
if len(counts) > 1 and 1 in counts:
    lines += ["", "## Thread scaling", "",
              "SIMD build, fastest run per thread count: speedup = particle-steps/s over the "
              "1-thread rate, parallel efficiency = speedup / threads; the serial fraction is "
              "the share of the step in single-thread sections (Amdahl's s), with the barriers "
              "per step.", "",
              "| workload | N | threads | particle-steps/s | speedup | efficiency | serial % | barriers/step |",
              "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for workload, n in sorted({k[:2] for k in by_key}, key=lambda k: (k[0] != "lattice", k[1])):
        one = by_key.get((workload, n, 1, "simd"))
        for t in counts:
            r = by_key.get((workload, n, t, "simd"))
            if one is None or r is None:
                continue
            speedup = r["particle_steps_per_second"] / one["particle_steps_per_second"]
            lines.append(f"| {workload} | {n} | {t} | {r['particle_steps_per_second']:.3g} | "
                         f"{speedup:.2f} | {speedup / t:.2f} | {100.0 * r['serial_fraction']:.2f} | "
                         f"{r['barriers_per_step']:.2f} |")
if int(cpus) <= max(r["threads"] for r in runs):
    lines += ["", f"Only {cpus} CPUs: the multi-thread rows share them with everything else on "
              "the machine and are not a measurement of thread scaling."]
lines += ["", "SIMD ISA per build: " + ", ".join(
    sorted({f"{r['build']}: {r['simd']}" for r in runs})) + "."]
reorder = {}
for path in glob.glob(os.path.join(results, "reorder", "*.json")):
    with open(path) as f:
        r = json.load(f)
    reorder[(r["particles"], r["reorder_every"])] = r
if reorder:
    lines += ["", "## Spatial reordering", "",
              "The lattice stored in random order (`bench --shuffle`), renumbered in cell order "
              "every 20 neighbour builds (`--reorder-every 20`, the default) or never (`0`); "
              "SIMD build, 1 thread.", "",
              "| N | renumbered every 20 builds | never | gain |", "|---:|---:|---:|---:|"]
    for n in sorted({k[0] for k in reorder}):
        on, off = reorder.get((n, 20)), reorder.get((n, 0))
        if on and off:
            lines.append(f"| {n} | {on['particle_steps_per_second']:.3g} | "
                         f"{off['particle_steps_per_second']:.3g} | "
                         f"{on['particle_steps_per_second'] / off['particle_steps_per_second']:.2f} |")
with open(os.path.join(results, "table.md"), "w") as f:
    f.write("\n".join(lines) + "\n")
print("\n".join(lines))

fig, ax = plt.subplots(figsize=(7, 4.5))
for build, style in (("simd", "-"), ("scalar", "--")):
    for threads in sorted({r["threads"] for r in runs}):
        lattice = sorted((r for r in runs if r["build"] == build and r["threads"] == threads
                          and r["workload"] == "lattice"), key=lambda r: r["particles"])
        if not lattice:
            continue
        line, = ax.plot([r["particles"] for r in lattice],
                        [r["ns_per_particle_step"] for r in lattice], style, marker="o",
                        label=f"lattice, {build}, {threads} thread{'s' if threads > 1 else ''}")
        reference = [r for r in runs if r["build"] == build and r["threads"] == threads
                     and r["workload"] == "reference"]
        for r in reference:
            ax.plot(r["particles"], r["ns_per_particle_step"], "*", markersize=12,
                    color=line.get_color(), label=f"reference, {build}, {threads} thr.")
ax.set_xscale("log")
ax.set_ylim(bottom=0)
ax.set_xlabel("particles N")
ax.set_ylabel("wall ns per particle-step")
ax.set_title("vibrotriax bench: cost per particle-step")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(os.path.join(results, "cost_per_particle_step.png"), dpi=120)
PY
echo "wrote $results/table.md and $results/cost_per_particle_step.png"
