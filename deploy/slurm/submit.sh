#!/bin/bash
# Submits a sharded celltwin batch to Slurm: an array of SHARDS tasks (array.sbatch), then the
# merge (merge.sbatch) once all of them succeeded. Prints the two job ids.
#
#   deploy/slurm/submit.sh WORLD EPISODES SHARDS OUT [celltwin run options...]
#
# OUT must be on a file system every node sees. Logs go to OUT/logs/. The binary is $CELLTWIN
# (an absolute path every node can run), else `celltwin` on PATH. Extra sbatch options for both
# jobs (partition, account, time) go in $SBATCH_ARGS.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if [ $# -lt 4 ]; then
  echo "usage: $0 WORLD EPISODES SHARDS OUT [celltwin run options...]" >&2
  exit 2
fi
world=$1 episodes=$2 shards=$3 out=$4
shift 4
case $shards in
  ''|*[!0-9]*|0) echo "$0: SHARDS must be a positive integer, got '$shards'" >&2; exit 2 ;;
esac
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array="0-$((shards - 1))" --output="$out/logs/shard-%a.out" \
  "$here/array.sbatch" "$world" "$episodes" "$out" "$@")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$array" --kill-on-invalid-dep=yes --output="$out/logs/merge.out" \
  "$here/merge.sbatch" "$out")
merge=${merge%%;*}
echo "$array $merge"
