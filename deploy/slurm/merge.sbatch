#!/bin/bash
# Joins the shards under OUT into OUT/episodes.jsonl, OUT/summary.json (and OUT/WORLD.rrd when
# the shards recorded): the files the unsharded run would have written. Submit it with
# --dependency=afterok:<array job id> (submit.sh does), so it runs once every shard succeeded.
#
#   sbatch --dependency=afterok:JOBID merge.sbatch OUT
#SBATCH --job-name=celltwin-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=celltwin-merge-%j.out
set -euo pipefail
if [ $# -ne 1 ]; then
  echo "usage: sbatch --dependency=afterok:JOBID merge.sbatch OUT" >&2
  exit 2
fi
exec "${CELLTWIN:-celltwin}" merge "$1"
