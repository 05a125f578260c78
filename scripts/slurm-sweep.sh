#!/usr/bin/env bash
# A psps sweep as a Slurm job array: one array task per shard, then one merge.
#
#   cargo build --release --bin psps          # once, on a login node (shared file system)
#   sbatch --array=1-16 scripts/slurm-sweep.sh scenes/sweeps/feeding-2d-schedules.toml out/sweep
#   # when all tasks are done (or chain it: sbatch --dependency=afterok:<jobid> ...):
#   ./target/release/psps merge out/sweep/shard-* --out out/sweep/merged
#
# Each task runs shard $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT into its own folder.
# The shard assignment is a stable hash of each run's parameters, so any task
# can be re-submitted: a re-run resumes, skipping the runs already in its
# runs.jsonl, and a task killed at any moment loses no finished run.
#SBATCH --job-name=psps-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=psps-sweep-%A_%a.log
set -euo pipefail

grid=${1:?usage: sbatch --array=1-N slurm-sweep.sh GRID.toml OUTDIR}
outdir=${2:?usage: sbatch --array=1-N slurm-sweep.sh GRID.toml OUTDIR}
k=${SLURM_ARRAY_TASK_ID:?run this as a job array: sbatch --array=1-N}
n=${SLURM_ARRAY_TASK_COUNT:?run this as a job array: sbatch --array=1-N}
bin=${PSPS_BIN:-./target/release/psps}

exec "$bin" sweep --grid "$grid" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$outdir/shard-$k"
