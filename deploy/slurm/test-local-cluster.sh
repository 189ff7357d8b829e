#!/bin/bash
# The Slurm path for real, on one machine: installs Debian's slurm-wlm and munge if missing,
# starts a one-node cluster on loopback (munged, slurmctld, slurmd), submits a sharded batch
# with submit.sh (the array, then the merge after it), waits, runs the same batch unsharded,
# and compares the two: episodes.jsonl and summary.json must be equal byte for byte once the
# wall-clock fields (wall_time_s, wall_profile) are blanked. Stops the daemons it started.
#
#   sudo deploy/slurm/test-local-cluster.sh          # from the repository, as root
#
# Environment (all optional):
#   CELLTWIN      the binary (default: built with cargo build --release -p celltwin)
#   WORLD         world file (default worlds/kr16_stereo.toml)
#   EPISODES      episodes of the batch (default 6)
#   SHARDS        array size (default 3)
#   WORK          scratch directory (default /tmp/celltwin-slurm-test; wiped at start)
#   KEEP_CLUSTER  1: leave the daemons running (stop them with: deploy/slurm/test-local-cluster.sh stop)
#   RUN_ARGS      more `celltwin run` options for both batches (default --no-record)
# Exit status 0 when the merged batch is the unsharded one, 1 when not, 2 on a setup failure.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
WORK=${WORK:-/tmp/celltwin-slurm-test}
WORLD=${WORLD:-worlds/kr16_stereo.toml}
EPISODES=${EPISODES:-6}
SHARDS=${SHARDS:-3}
RUN_ARGS=${RUN_ARGS:---no-record}
conf_dir=$WORK/slurm
export SLURM_CONF=$conf_dir/slurm.conf
# The prepared-cell cache of every run here (the shards share it, and the unsharded run reads
# what they wrote): under WORK, not in root's home.
export XDG_CACHE_HOME=$WORK/cache
# Ports of our own, so that a Slurm already on the machine is left alone.
ctld_port=16817
slurmd_port=16818

say() { printf '== %s\n' "$*"; }
die() { printf 'test-local-cluster: %s\n' "$*" >&2; exit 2; }

# Stops the daemons this script started (by the pids they wrote), nothing else.
stop_daemons() {
  for pidfile in "$conf_dir/slurmd.pid" "$conf_dir/slurmctld.pid" "$conf_dir/munged.pid"; do
    [ -s "$pidfile" ] || continue
    pid=$(cat "$pidfile")
    if kill -0 "$pid" 2>/dev/null; then
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      say "stopped $(basename "$pidfile" .pid) (pid $pid)"
    fi
    rm -f "$pidfile"
  done
}

if [ "${1:-}" = stop ]; then
  stop_daemons
  exit 0
fi
[ "$(id -u)" -eq 0 ] || die "run as root (it installs packages and starts the Slurm daemons): sudo $0"

say "packages"
need=()
command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null || need+=(slurm-wlm)
command -v munged >/dev/null || need+=(munge)
command -v jq >/dev/null || need+=(jq)
if [ ${#need[@]} -gt 0 ]; then
  say "installing ${need[*]}"
  apt-get update -q >/dev/null
  # No service starts at install time (this script starts its own daemons), unless the
  # machine already has a policy of its own.
  policy=
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    policy=/usr/sbin/policy-rc.d
    printf '#!/bin/sh\nexit 101\n' >"$policy" && chmod +x "$policy"
  fi
  installed=0
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${need[@]}" >/dev/null && installed=1
  [ -z "$policy" ] || rm -f "$policy"
  [ $installed = 1 ] || die "apt-get install ${need[*]} failed"
fi
echo "$(slurmctld -V), $(munged --version 2>&1 | awk '{print $1; exit}')"

if [ -z "${CELLTWIN:-}" ]; then
  say "building celltwin"
  (cd "$repo" && cargo build --release -p celltwin -q) || die "cargo build failed"
  CELLTWIN=${CARGO_TARGET_DIR:-$repo/target}/release/celltwin
fi
[ -x "$CELLTWIN" ] || die "$CELLTWIN: not an executable"
CELLTWIN=$(cd "$(dirname "$CELLTWIN")" && pwd)/$(basename "$CELLTWIN")
export CELLTWIN
echo "celltwin: $CELLTWIN"

say "cluster in $conf_dir"
stop_daemons
rm -rf "$WORK"
mkdir -p "$conf_dir/state" "$conf_dir/spool" "$WORK/sharded"
trap '[ "${KEEP_CLUSTER:-0}" = 1 ] || stop_daemons' EXIT

# munge: a key of our own and a daemon of our own on its own socket.
munge_socket=$conf_dir/munge.socket
mkdir -p "$conf_dir/munge"
dd if=/dev/urandom of="$conf_dir/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$conf_dir/munge" && chmod 400 "$conf_dir/munge/munge.key"
munged --force --key-file="$conf_dir/munge/munge.key" --socket="$munge_socket" \
  --pid-file="$conf_dir/munged.pid" --log-file="$conf_dir/munged.log" --seed-file="$conf_dir/munge/munged.seed" \
  || die "munged did not start: $(tail -3 "$conf_dir/munged.log" 2>/dev/null)"
munge -n -S "$munge_socket" | unmunge -S "$munge_socket" >/dev/null || die "munge credentials do not round-trip"

host=$(hostname -s)
node=$(slurmd -C | head -1)   # NodeName=<host> CPUs=.. Boards=.. SocketsPerBoard=.. CoresPerSocket=.. ThreadsPerCore=.. RealMemory=..
[[ $node == NodeName=* ]] || die "slurmd -C printed no node line: $node"
node=${node/NodeName=$host /NodeName=$host NodeAddr=127.0.0.1 }
cat >"$SLURM_CONF" <<CONF
# One node on loopback, written by deploy/slurm/test-local-cluster.sh.
ClusterName=celltwin-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$munge_socket
CredType=cred/munge
StateSaveLocation=$conf_dir/state
SlurmdSpoolDir=$conf_dir/spool
SlurmctldPidFile=$conf_dir/slurmctld.pid
SlurmdPidFile=$conf_dir/slurmd.pid
SlurmctldLogFile=$conf_dir/slurmctld.log
SlurmdLogFile=$conf_dir/slurmd.log
# No cgroups: they are not there in every container.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmdTimeout=60
MinJobAge=600
$node State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -f "$SLURM_CONF" -i || die "slurmctld did not start: $(tail -5 "$conf_dir/slurmctld.log")"
slurmd -f "$SLURM_CONF" -N "$host" || die "slurmd did not start: $(tail -5 "$conf_dir/slurmd.log")"
state=
for _ in $(seq 60); do
  state=$(sinfo -h -N -n "$host" -o '%T' 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || die "node $host is '$state', not idle, after 60 s: $(tail -5 "$conf_dir/slurmd.log")"
sinfo -N -o '%N %T %c %m'

say "submitting $EPISODES episodes of $WORLD in $SHARDS shards"
cd "$repo"
# shellcheck disable=SC2086
read -r array merge < <("$here/submit.sh" "$WORLD" "$EPISODES" "$SHARDS" "$WORK/sharded" $RUN_ARGS)
echo "array job $array, merge job $merge (afterok:$array)"
start=$SECONDS
for _ in $(seq 1200); do
  [ -z "$(squeue -h -j "$array,$merge" -o '%i' 2>/dev/null)" ] && break
  sleep 1
done
squeue -h -j "$array,$merge" -o '%i' 2>/dev/null | grep -q . && die "jobs still queued after 20 minutes: $(squeue)"
echo "done in $((SECONDS - start)) s"
job_state() { scontrol show job "$1" 2>/dev/null | awk '{for (i = 1; i <= NF; i++) if ($i ~ /^(JobId|ArrayTaskId|JobState|ExitCode)=/) printf "%s ", $i} /ExitCode/ {print ""}'; }
job_state "$array"
job_state "$merge"
for f in "$WORK"/sharded/logs/shard-*.out; do
  echo "-- $(basename "$f")"
  grep -E '^celltwin: shard|^celltwin: prepared cell|^success|^episodes ' "$f" || cat "$f"
done
echo "-- merge.out"
cat "$WORK/sharded/logs/merge.out"
[ -s "$WORK/sharded/summary.json" ] || die "the merge wrote no summary.json"

say "the same batch unsharded"
# shellcheck disable=SC2086
"$CELLTWIN" run "$WORLD" --episodes "$EPISODES" --out "$WORK/unsharded" --no-shard $RUN_ARGS 2>&1 | grep -E '^celltwin: prepared cell|^success|^episodes '

say "comparing"
# Blanks the values of the wall-clock fields, leaving every other byte as written.
blank_wall() { sed -zE 's/("wall_time_s": ?)[-0-9.eE+]+/\1_/g; s/("wall_profile": ?)\{[^}]*\}/\1_/g' "$1"; }
status=0
for f in episodes.jsonl summary.json; do
  a=$WORK/unsharded/$f b=$WORK/sharded/$f
  if cmp -s <(blank_wall "$a") <(blank_wall "$b"); then
    raw=$(cmp -s "$a" "$b" && echo "identical" || echo "differ only in wall-clock fields")
    echo "$f: same bytes apart from wall-clock fields ($(wc -c <"$b") bytes; raw files $raw)"
  else
    echo "$f: DIFFERENT beyond wall-clock fields"
    diff <(blank_wall "$a" | tr ',' '\n') <(blank_wall "$b" | tr ',' '\n') | head -20 || true
    status=1
  fi
done
jq -r '"merged: \(.episodes) episodes, \(.successes) succeeded, seed \(.seed)"' "$WORK/sharded/summary.json"
[ $status -eq 0 ] && say "PASS: the merged batch is the unsharded batch" || say "FAIL"
exit $status
