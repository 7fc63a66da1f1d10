#!/bin/bash
# One case of a vibrotriax sweep per Slurm array task.
#
#   N=$(vibrotriax sweep configs/sweep-amplitude.toml --list | grep -vc '^#\|^case')
#   JOB=$(sbatch --parsable --array=0-$((N - 1)) \
#                --export=ALL,SWEEP=configs/sweep-amplitude.toml,OUT=runs/sweep-amplitude \
#                scripts/slurm/sweep.sbatch)
#   sbatch --dependency=afterany:$JOB --wrap "build/vibrotriax sweep-collect runs/sweep-amplitude"
#
# The first task of each seed to start makes that seed's phases 1-2 (it holds
# OUT/seed-<s>/base.lock, an flock: the shared file system must support
# locks, as NFS and Lustre mounted with -o flock do); the other tasks of the
# seed wait for the state they fork from (point A, or the end of compaction
# for a sweep of shear keys), at most --base-timeout seconds, so
# give the array enough --time for the base run plus one case. A failed,
# killed or timed-out task is re-run by submitting the same index again
# (--array=K): finished cases are skipped, stopped ones resume from their
# checkpoints, nothing else is redone.
#
# Without Slurm, the same with GNU parallel (4 cases at a time):
#   vibrotriax sweep SWEEP.toml --list | grep -v '^#\|^case' | cut -d' ' -f1 |
#     parallel -j 4 vibrotriax sweep SWEEP.toml --out OUT --case {} --threads 1 --quiet
#   vibrotriax sweep-collect OUT
# (or simply `vibrotriax sweep SWEEP.toml --out OUT --jobs 4` on one machine).
#
#SBATCH --job-name=vibrotriax-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=08:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
: "${SWEEP:?set SWEEP to the sweep file (sbatch --export=ALL,SWEEP=...,OUT=...)}"
: "${OUT:?set OUT to the sweep directory}"
VIBROTRIAX=${VIBROTRIAX:-build/vibrotriax}
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# srun forwards Slurm's SIGTERM at the time limit: the case writes a
# checkpoint and stops, and re-running the task resumes it.
exec srun "$VIBROTRIAX" sweep "$SWEEP" --out "$OUT" --case "$SLURM_ARRAY_TASK_ID" \
     --threads "$OMP_NUM_THREADS" --checkpoint-every 30min
