#!/usr/bin/env bash
# A psps sweep as a Slurm job array: one array task per shard, then one merge.
#
#   cargo build --release --bin psps          # once, on a login node (shared file system)
#   sbatch --array=1-16 scripts/slurm-sweep.sh scenes/sweeps/feeding-2d-schedules.toml out/sweep
#   # when all tasks are done (or chain it: sbatch --dependency=afterok:<jobid> ...):
#   target/release/psps merge out/sweep/shard-* --out out/sweep/merged
#
# Each task runs shard $SLURM_ARRAY_TASK_ID of N into its own folder OUTDIR/shard-K.
# N is the third argument, or else the size of the array when it is 1-N.
# The shard assignment is a stable hash of each run's parameters, so any task
# can be re-run: `scontrol requeue <jobid>_<K>`, or a new submission of some
# shards with N given, e.g. `sbatch --array=3,7 slurm-sweep.sh GRID OUTDIR 16`.
# A re-run resumes, skipping the runs already in its runs.jsonl, and a task
# killed at any moment (scancel, time limit, node failure) loses no finished run.
# scripts/test-slurm.sh runs this on a single-node Slurm, with a cancel and a requeue.
#
# The binary: $PSPS_BIN, else $CARGO_TARGET_DIR/release/psps, else target/release/psps
# (relative to the submission folder; sbatch passes the environment on).
# --cpus-per-task is the number of parallel runs of each task; override it on
# the command line (`sbatch --cpus-per-task=2 ...`) to suit the nodes.
#SBATCH --job-name=psps-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=psps-sweep-%A_%a.log
set -euo pipefail

usage="usage: sbatch --array=1-N slurm-sweep.sh GRID.toml OUTDIR [N]"
grid=${1:?$usage}
outdir=${2:?$usage}
k=${SLURM_ARRAY_TASK_ID:?run this as a job array: $usage}
if [[ $# -ge 3 ]]; then
    n=$3
elif [[ ${SLURM_ARRAY_TASK_MIN:-} == 1 && ${SLURM_ARRAY_TASK_MAX:-} == "${SLURM_ARRAY_TASK_COUNT:-}" ]]; then
    n=$SLURM_ARRAY_TASK_COUNT
else
    echo "slurm-sweep.sh: the array is not 1-N (--array=${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?}," \
        "${SLURM_ARRAY_TASK_COUNT:-?} tasks): give the number of shards N as the third argument" >&2
    exit 2
fi
bin=${PSPS_BIN:-${CARGO_TARGET_DIR:-target}/release/psps}
if [[ ! -x $bin ]]; then
    echo "slurm-sweep.sh: no psps binary at $bin (from $(pwd)): build it with" \
        "\`cargo build --release --bin psps\` or set PSPS_BIN" >&2
    exit 2
fi

echo "slurm-sweep.sh: job ${SLURM_ARRAY_JOB_ID:-?}_$k on $(hostname): shard $k/$n of $grid -> $outdir/shard-$k"
exec "$bin" sweep --grid "$grid" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$outdir/shard-$k"
