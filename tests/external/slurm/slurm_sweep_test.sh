#!/bin/bash
# The Slurm path of a sweep, on the real programs: scripts/slurm/sweep.sbatch
# submitted as its header and the README say, on the one-node cluster of
# scripts/slurm/local-cluster.sh (start it first; this test never skips: no
# Slurm, or no idle node, is a failure).
#
#   scripts/slurm/local-cluster.sh
#   VIBROTRIAX=build/vibrotriax tests/external/slurm/slurm_sweep_test.sh
#
# 1. a 2 seeds x 2 amplitudes sweep over configs/small.toml as a job array,
#    then `sweep-collect`;
# 2. the same sweep with `vibrotriax sweep --jobs 2 --threads 1`: sweep.csv
#    must be the same, row for row, except the wall_seconds column;
# 3. one case of a longer sweep (5 s of vibration) is cancelled with scancel
#    in the middle of its vibration (SIGTERM: the case writes a checkpoint and
#    exits 143), submitted again with --array=K, and must finish with the
#    numbers of the same case run without interruption, bit for bit.
# Everything happens in a mktemp -d scratch directory, removed at the end
# (KEEP_SCRATCH=1 keeps it). Exit 0 on success, 1 with a message otherwise.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
VIBROTRIAX=${VIBROTRIAX:-build/vibrotriax}
[[ $VIBROTRIAX == /* ]] || VIBROTRIAX=$ROOT/$VIBROTRIAX
SBATCH_SCRIPT=$ROOT/scripts/slurm/sweep.sbatch
BASE_CONFIG=$ROOT/configs/small.toml
# Seconds to wait for a job array to finish.
JOB_TIMEOUT=${SLURM_TEST_JOB_TIMEOUT:-150}
CPUS_PER_TASK=1

T_START=$EPOCHREALTIME
SCRATCH=''
JOBS=()
REF_PID=''

fail() {
    printf 'slurm_sweep_test: FAIL: %s\n' "$*" >&2
    exit 1
}
note() { printf 'slurm_sweep_test: %s\n' "$*"; }
elapsed() { awk -v a="$1" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }'; }

cleanup() {
    local rc=$? j i
    if [[ -n $REF_PID ]] && kill -0 "$REF_PID" 2>/dev/null; then
        kill -TERM "$REF_PID" 2>/dev/null || true
        wait "$REF_PID" 2>/dev/null || true
    fi
    for j in "${JOBS[@]}"; do
        scancel "$j" 2>/dev/null || true
    done
    if [[ -n $SCRATCH && -d $SCRATCH ]]; then
        if [[ ${KEEP_SCRATCH:-0} == 1 ]]; then
            note "scratch kept: $SCRATCH"
        else
            # Cancelled jobs may still be writing for a moment.
            for j in "${JOBS[@]}"; do
                for ((i = 0; i < 80; i++)); do
                    [[ -z $(squeue -h -j "$j" 2>/dev/null) ]] && break
                    sleep 0.5
                done
            done
            rm -rf "$SCRATCH"
        fi
    fi
    if ((rc == 0)); then
        note "PASS in $(elapsed "$T_START") s"
    else
        note "failed after $(elapsed "$T_START") s" >&2
    fi
}
trap cleanup EXIT

# Waits until job $1 (all its array tasks) has left squeue, at most $2 s.
wait_gone() {
    local job=$1 timeout=$2 t0=$EPOCHREALTIME out errors=0
    while :; do
        if out=$(squeue -h -j "$job" -o '%i %T' 2>&1); then
            [[ -z $out ]] && return 0
            errors=0
        elif [[ $out == *"Invalid job id"* ]]; then
            return 0
        else
            ((++errors))
            ((errors < 20)) || fail "squeue keeps failing for job $job: $out"
        fi
        if awk -v a="$t0" -v b="$EPOCHREALTIME" -v t="$timeout" 'BEGIN { exit !(b - a > t) }'; then
            squeue -j "$job" >&2 || true
            fail "job $job is still queued or running after $timeout s"
        fi
        sleep 0.5
    done
}

# Every array task of job $1 must have ended with state $2 (e.g. COMPLETED).
check_job_state() {
    local job=$1 want=$2 records line state code task
    records=$(scontrol -o show job "$job" 2>&1) ||
        fail "scontrol show job $job failed: $records"
    [[ -n $records ]] || fail "scontrol knows nothing of job $job"
    while IFS= read -r line; do
        state=$(grep -o 'JobState=[A-Z_]*' <<<"$line" | cut -d= -f2 || true)
        code=$(grep -o ' ExitCode=[0-9:]*' <<<"$line" | cut -d= -f2 || true)
        task=$(grep -o 'ArrayTaskId=[0-9]*' <<<"$line" | cut -d= -f2 || true)
        if [[ $state != "$want" ]]; then
            show_outputs "$job"
            fail "job ${job}_${task:-?} ended ${state:-in an unknown state} (ExitCode $code), expected $want"
        fi
    done <<<"$records"
}

# Submits sweep.sbatch as documented; prints the job id.
submit() {
    local array=$1 sweep=$2 out=$3 job
    job=$(sbatch --parsable --array="$array" --cpus-per-task="$CPUS_PER_TASK" \
        --chdir="$SCRATCH" --output="$SCRATCH/slurm-%A_%a.out" \
        --export=ALL,SWEEP="$sweep",OUT="$out",VIBROTRIAX="$VIBROTRIAX" \
        "$SBATCH_SCRIPT") || fail "sbatch --array=$array $SBATCH_SCRIPT failed"
    job=${job%%;*}
    [[ $job =~ ^[0-9]+$ ]] || fail "sbatch --parsable printed '$job', not a job id"
    printf '%s\n' "$job"
}

show_outputs() {
    local f
    for f in "$SCRATCH"/slurm-"$1"_*.out; do
        [[ -e $f ]] || continue
        printf -- '--- %s\n' "$f" >&2
        tail -n 25 "$f" >&2
    done
}

# --- preconditions: never skip --------------------------------------------
command -v sinfo >/dev/null || fail "sinfo not found: Slurm is not installed (run scripts/slurm/local-cluster.sh)"
for tool in sbatch squeue scancel scontrol python3; do
    command -v "$tool" >/dev/null || fail "$tool not found"
done
[[ -x $VIBROTRIAX ]] || fail "VIBROTRIAX=$VIBROTRIAX is not an executable"
[[ -r $SBATCH_SCRIPT ]] || fail "$SBATCH_SCRIPT is missing"
[[ -r $BASE_CONFIG ]] || fail "$BASE_CONFIG is missing"
states=$(sinfo -h -o '%T' 2>&1) || fail "sinfo failed (is slurmctld running? run scripts/slurm/local-cluster.sh): $states"
grep -q -E '^(idle|mixed)$' <<<"$states" ||
    fail "no idle node in sinfo (states: $(tr '\n' ' ' <<<"$states")); run scripts/slurm/local-cluster.sh"

SCRATCH=$(mktemp -d /tmp/slurm-sweep-test.XXXXXX)
note "binary $VIBROTRIAX, scratch $SCRATCH"

SWEEP=$SCRATCH/sweep.toml
cat >"$SWEEP" <<EOF
[sweep]
base = "$BASE_CONFIG"
set = ["vibration.duration = 0.04"]
vary = "amplitude"
amplitudes = [0.3, 1.0]
frequency = 125.0
seeds = [1, 2]
EOF
# Case K of this one is cancelled mid-vibration: 5 s of simulated vibration
# (a few seconds of wall time; its base shears as long past point A).
LONG=$SCRATCH/sweep-long.toml
cat >"$LONG" <<EOF
[sweep]
base = "$BASE_CONFIG"
set = ["vibration.duration = 5.0"]
vary = "amplitude"
amplitudes = [0.3, 1.0]
frequency = 125.0
seeds = [1]
EOF
K=1

# --- part 1: the job array, then sweep-collect -----------------------------
t=$EPOCHREALTIME
# N as in sweep.sbatch's header.
N=$("$VIBROTRIAX" sweep "$SWEEP" --list | grep -vc '^#\|^case') || fail "sweep --list failed"
((N == 4)) || fail "sweep --list gives $N cases, expected 4"
OUT=$SCRATCH/out-slurm
JOB=$(submit "0-$((N - 1))" "$SWEEP" "$OUT")
JOBS+=("$JOB")
note "part 1: job array $JOB (0-$((N - 1))) submitted"
wait_gone "$JOB" "$JOB_TIMEOUT"
check_job_state "$JOB" COMPLETED
"$VIBROTRIAX" sweep-collect "$OUT" || {
    show_outputs "$JOB"
    fail "sweep-collect $OUT failed"
}
[[ -s $OUT/sweep.csv ]] || fail "no $OUT/sweep.csv after sweep-collect"
note "part 1 (Slurm array of $N cases + sweep-collect): $(elapsed "$t") s"

# --- part 2: the same sweep on this machine; sweep.csv must agree ----------
t=$EPOCHREALTIME
OUT2=$SCRATCH/out-local
"$VIBROTRIAX" sweep "$SWEEP" --out "$OUT2" --jobs 2 --threads 1 --quiet >"$SCRATCH/local.log" 2>&1 || {
    tail -n 30 "$SCRATCH/local.log" >&2
    fail "vibrotriax sweep --jobs 2 failed"
}
python3 - "$OUT/sweep.csv" "$OUT2/sweep.csv" "$SCRATCH" <<'EOF' || fail "sweep.csv of the Slurm run and of the local run differ"
import csv, subprocess, sys
a_path, b_path, scratch = sys.argv[1:4]

def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or "wall_seconds" not in rows[0]:
        sys.exit(f"{path}: no header with wall_seconds")
    drop = rows[0].index("wall_seconds")
    return [[v for i, v in enumerate(r) if i != drop] for r in rows]

a, b = table(a_path), table(b_path)
if len(a) != 5:
    sys.exit(f"{a_path}: {len(a) - 1} rows, expected 4")
if a == b:
    print(f"slurm_sweep_test: sweep.csv agree: {len(a) - 1} rows x {len(a[0])} columns (wall_seconds ignored)")
    sys.exit(0)
files = []
for name, t in (("slurm", a), ("local", b)):
    p = f"{scratch}/{name}-sweep.csv"
    with open(p, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(t)
    files.append(p)
subprocess.run(["diff", "-u", *files], stdout=sys.stderr)
sys.exit(1)
EOF
note "part 2 (local sweep --jobs 2 + compare): $(elapsed "$t") s"

# --- part 3: scancel in mid-case, resubmit --array=K, same numbers ---------
t=$EPOCHREALTIME
OUT3=$SCRATCH/out-cancel
OUT4=$SCRATCH/out-reference
# The uninterrupted reference, beside the Slurm task (one core each).
"$VIBROTRIAX" sweep "$LONG" --out "$OUT4" --case "$K" --threads 1 --quiet >"$SCRATCH/reference.log" 2>&1 &
REF_PID=$!
JOB3=$(submit "$K" "$LONG" "$OUT3")
JOBS+=("$JOB3")
LOG3=$SCRATCH/slurm-${JOB3}_$K.out
CASE3=$OUT3/case-$K
note "part 3: job ${JOB3}_$K submitted; waiting for its vibration stage"
t_wait=$EPOCHREALTIME
until [[ -e $CASE3/results.h5 ]] && grep -q '^\[vibration\] started' "$LOG3" 2>/dev/null; do
    state=$(squeue -h -j "$JOB3" -o '%T' 2>/dev/null || true)
    if [[ -z $state ]]; then
        show_outputs "$JOB3"
        fail "job ${JOB3}_$K ended before its vibration stage started"
    fi
    if awk -v a="$t_wait" -v b="$EPOCHREALTIME" -v t="$JOB_TIMEOUT" 'BEGIN { exit !(b - a > t) }'; then
        show_outputs "$JOB3"
        fail "case $K did not reach its vibration stage within $JOB_TIMEOUT s"
    fi
    sleep 0.2
done
sleep 1
[[ ! -e $CASE3/summary.json ]] ||
    fail "case $K finished before it could be cancelled; make its vibration longer"
note "part 3: vibration running after $(elapsed "$t_wait") s; scancel $JOB3"
scancel "$JOB3" || fail "scancel $JOB3 failed"
wait_gone "$JOB3" 60
check_job_state "$JOB3" CANCELLED
grep -q 'Exited with exit code 143' "$LOG3" || {
    show_outputs "$JOB3"
    fail "the cancelled case did not exit with 143 (SIGTERM after a checkpoint)"
}
shopt -s nullglob
ckpts=("$CASE3"/checkpoints/*.h5)
shopt -u nullglob
((${#ckpts[@]} > 0)) || fail "no checkpoint in $CASE3/checkpoints after scancel"
[[ ! -e $CASE3/checkpoints/final.h5 ]] || fail "$CASE3 has final.h5: the case was not stopped mid-run"
if [[ -e $CASE3/summary.json ]] && grep -q '"status": *"completed"' "$CASE3/summary.json"; then
    fail "$CASE3/summary.json says completed after scancel"
fi
note "part 3: cancelled; checkpoint ${ckpts[*]##*/}, no completed summary"

JOB4=$(submit "$K" "$LONG" "$OUT3")
JOBS+=("$JOB4")
note "part 3: resubmitted as job ${JOB4}_$K"
wait_gone "$JOB4" "$JOB_TIMEOUT"
check_job_state "$JOB4" COMPLETED
wait "$REF_PID" || {
    tail -n 30 "$SCRATCH/reference.log" >&2
    fail "the uninterrupted reference run of case $K failed"
}
/usr/bin/python3 - "$CASE3/summary.json" "$OUT4/case-$K/summary.json" <<'EOF' || fail "the resumed case differs from the uninterrupted one"
import json, sys
a_path, b_path = sys.argv[1:3]
a, b = (json.load(open(p)) for p in (a_path, b_path))
if a.get("status") != "completed":
    sys.exit(f"{a_path}: status {a.get('status')!r}, not completed")
bad = 0
for key in ("phi_A_deg", "phi_B_deg", "delta_phi_deg", "eps_v_A", "eps_v_B"):
    x, y = a.get(key), b.get(key)
    same = isinstance(x, float) and isinstance(y, float) and x.hex() == y.hex()
    print(f"  {key:14s} resumed {x!r:24} uninterrupted {y!r:24} {'same bits' if same else 'DIFFERENT'}")
    bad += not same
# ... and every dataset of results.h5, bit for bit.
import h5py, numpy as np
def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out
ra, rb = (datasets(p.replace("summary.json", "results.h5")) for p in (a_path, b_path))
if ra.keys() != rb.keys():
    print(f"  results.h5 datasets differ: {sorted(ra.keys() ^ rb.keys())}")
    bad += 1
differ = [k for k in ra.keys() & rb.keys() if ra[k].tobytes() != rb[k].tobytes() or ra[k].shape != rb[k].shape]
print(f"  results.h5: {len(ra)} datasets, {len(differ)} differ {sorted(differ)[:5]}")
bad += len(differ)
sys.exit(1 if bad else 0)
EOF
note "part 3 (cancel + resume + reference): $(elapsed "$t") s"
