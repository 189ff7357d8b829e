#!/bin/bash
# One shard of a celltwin batch per array task: celltwin reads its shard from
# SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT, and writes
# OUT/shard-IIII-of-NNNN/. A task that is requeued or resubmitted overwrites its shard safely.
#
#   sbatch --array=0-7 array.sbatch WORLD EPISODES OUT [celltwin run options...]
#
# The array must be a range (0-7, or 10-17; a step such as 0-14:2 works too); its size is the
# number of shards. submit.sh sets it and chains merge.sbatch. The binary is $CELLTWIN, else
# `celltwin` on PATH.
#SBATCH --job-name=celltwin-shard
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=celltwin-shard-%A_%a.out
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: sbatch --array=0-(N-1) array.sbatch WORLD EPISODES OUT [celltwin run options...]" >&2
  exit 2
fi
world=$1 episodes=$2 out=$3
shift 3
exec "${CELLTWIN:-celltwin}" run "$world" --episodes "$episodes" --out "$out" --threads "${SLURM_CPUS_PER_TASK:-1}" "$@"
