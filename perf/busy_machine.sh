#!/usr/bin/env bash
# The reference run (configs/paper.toml) on an idle machine and beside a CPU
# hog on one core (a busy loop this script starts and stops itself), with
# the old waiting policy (libgomp's default, GOMP_SPINCOUNT=300000, on all
# cores) and the new one (vibrotriax's: spin 1000 then sleep, the thread
# count tuned while it runs), fixed thread counts for comparison, and two
# default runs started at once. Prints a Markdown table of wall times, each
# the fastest of --repeat runs (default 1; the effects measured are large).
#
#   perf/busy_machine.sh [--binary build/vibrotriax] [--config CONFIG] [--repeat N]
#
# Check the machine is otherwise idle first (uptime): the hog must be the
# only other work.
set -euo pipefail
cd "$(dirname "$0")/.."
binary=build/vibrotriax config=configs/paper.toml repeat=1
while (($#)); do
  case $1 in
    --binary) binary=$2; shift ;;
    --config) config=$2; shift ;;
    --repeat) repeat=$2; shift ;;
    *) echo "perf/busy_machine.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[[ -x $binary ]] || ./scripts/build.sh vibrotriax
scratch=$(mktemp -d)
hog=''
stop_hog() {
  if [[ -n $hog ]]; then
    kill "$hog" 2>/dev/null || true
    wait "$hog" 2>/dev/null || true
  fi
  hog=''
}
trap 'stop_hog; rm -rf "$scratch"' EXIT
clean=(env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT -u VIBROTRIAX_WAIT_POLICY -u OMP_NUM_THREADS)

# One run: its wall time in seconds, and the threads it ended with.
one_run() {  # name, then env words and run options
  local name=$1; shift
  local t0=$EPOCHREALTIME
  "${clean[@]}" "$@" --out "$scratch/$name" --force --quiet >/dev/null
  /usr/bin/python3 - "$scratch/$name/summary.json" "$t0" "$EPOCHREALTIME" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"{float(sys.argv[3]) - float(sys.argv[2]):.2f} {s['host']['threads_final']}")
PY
}
fastest() {  # name, command...
  local best='' threads='' name=$1; shift
  for ((k = 0; k < repeat; k++)); do
    read -r t n < <(one_run "$name" "$@")
    if [[ -z $best ]] || awk -v a="$t" -v b="$best" 'BEGIN { exit !(a < b) }'; then
      best=$t threads=$n
    fi
  done
  echo "$best $threads"
}
run=("$binary" run "$config")
cases=("1 thread|--threads 1" "2 threads, old policy|GOMP_SPINCOUNT=300000 --threads 2"
       "2 threads, passive|OMP_WAIT_POLICY=passive --threads 2" "2 threads, new policy|--threads 2"
       "default (new: tuned, spin 1000)|")
echo "$(uptime) -- $binary, $config, fastest of $repeat"
echo
echo "| machine | run | wall s | threads at the end | / best of its machine |"
echo "|---|---|---:|---:|---:|"
for machine in idle hog; do
  if [[ $machine == hog ]]; then
    taskset -c 0 bash -c 'while :; do :; done' &
    hog=$!
    sleep 1
  fi
  declare -A wall=() final=()
  for c in "${cases[@]}"; do
    label=${c%%|*} words=${c#*|}
    envs=() opts=()
    for w in $words; do [[ $w == *=* ]] && envs+=("$w") || opts+=("$w"); done
    read -r t n < <(fastest "$machine" env "${envs[@]}" "${run[@]}" "${opts[@]}")
    wall[$label]=$t final[$label]=$n
  done
  best=$(printf '%s\n' "${wall[@]}" | sort -g | head -n 1)
  for c in "${cases[@]}"; do
    label=${c%%|*}
    printf '| %s | %s | %s | %s | %.2f |\n' "$machine" "$label" "${wall[$label]}" \
      "${final[$label]}" "$(awk -v a="${wall[$label]}" -v b="$best" 'BEGIN { print a / b }')"
  done
  stop_hog
done
# Two default runs started at once, against one alone (the idle default).
for policy in new old; do
  extra=()
  [[ $policy == old ]] && extra=(GOMP_SPINCOUNT=300000)
  opts=()
  [[ $policy == old ]] && opts=(--threads 2)
  read -r alone _ < <(fastest alone env "${extra[@]}" "${run[@]}" "${opts[@]}")
  t0=$EPOCHREALTIME
  "${clean[@]}" "${extra[@]}" "${run[@]}" "${opts[@]}" --out "$scratch/a" --force --quiet >/dev/null &
  first=$!
  "${clean[@]}" "${extra[@]}" "${run[@]}" "${opts[@]}" --out "$scratch/b" --force --quiet >/dev/null &
  second=$!
  wait "$first"; t1=$EPOCHREALTIME
  wait "$second"; t2=$EPOCHREALTIME
  printf '| two at once | %s policy: each of two, against one alone (%s s) | %.2f, %.2f | | %.2f, %.2f |\n' \
    "$policy" "$alone" "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" \
    "$(awk -v a="$t0" -v b="$t2" 'BEGIN { print b - a }')" \
    "$(awk -v a="$t0" -v b="$t1" -v c="$alone" 'BEGIN { print (b - a) / c }')" \
    "$(awk -v a="$t0" -v b="$t2" -v c="$alone" 'BEGIN { print (b - a) / c }')"
done
