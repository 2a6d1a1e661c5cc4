#!/bin/sh
# A one-node Slurm cluster on localhost running `geomhair batch` as a job array (issue 20):
#   tests/batch/slurm_array.sh GEOMHAIR_EXECUTABLE WORKDIR
# starts munged, slurmctld and slurmd (as root, from a slurm.conf written into WORKDIR, on ports
# of their own), submits docs/cluster.md's job-array script over 3 tiny synthetic scans in 3
# shards with `sbatch --wait`, checks the combined summary (every scan done exactly once) and
# stops the daemons. Prints GEOMHAIR_SKIPPED and exits 0 when the daemons cannot start here
# (not root, Slurm or munge not installed, no usable ports).
set -u
# The daemons live in /usr/sbin, which a non-login environment may not have on its PATH.
PATH=$PATH:/usr/sbin:/sbin
export PATH
cli=$(readlink -f "$1")
work=$2
here=$(cd "$(dirname "$0")" && pwd)
skip() {
  echo "GEOMHAIR_SKIPPED: $*"
  exit 0
}
fail() {
  echo "FAILED: $*"
  for f in "$work"/slurmctld.log "$work"/slurmd.log "$work"/munged.log; do
    [ -f "$f" ] && { echo "--- $f"; tail -n 20 "$f"; }
  done
  exit 1
}

[ "$(id -u)" -eq 0 ] || skip "the one-node Slurm test needs root (to start munged, slurmctld and slurmd)"
for tool in munged slurmctld slurmd sbatch sinfo; do
  command -v "$tool" > /dev/null 2>&1 || skip "$tool is not installed (Debian: slurm-wlm, munge)"
done

rm -rf "$work"
mkdir -p "$work/state" "$work/spool" "$work/munge" || fail "cannot create $work"
work=$(readlink -f "$work")
chmod 700 "$work/munge"
# munge's socket in a short folder of its own (a Unix socket path has at most 107 characters).
sockets=$(mktemp -d /tmp/geomhair-munge.XXXXXX) || fail "mktemp"
chmod 755 "$sockets"

cleanup() {
  for pidfile in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/munged.pid"; do
    if [ -f "$pidfile" ]; then
      pid=$(cat "$pidfile")
      kill "$pid" 2> /dev/null
      for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$pid" 2> /dev/null || break; sleep 0.2; done
      kill -9 "$pid" 2> /dev/null
    fi
  done
  if [ -n "${sockets:-}" ]; then rm -rf "$sockets"; fi
}
trap cleanup EXIT
trap "exit 1" INT TERM HUP PIPE

# munge: its own key and socket, so that no system daemon is touched.
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 2> /dev/null
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$sockets/munge.sock" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munged.log" --seed-file="$work/munge/munged.seed" > "$work/munged.out" 2>&1 ||
  skip "munged does not start here: $(tail -n 1 "$work/munged.out")"

# Ports of our own (the first free pair from 16817).
port=16817
while [ $port -lt 16900 ]; do
  if ! (ss -ltn 2> /dev/null | grep -q ":$port \|:$((port + 1)) "); then break; fi
  port=$((port + 2))
done
node=$(hostname -s)
cpus=$(nproc)
memory=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)
cat > "$work/slurm.conf" << EOF
ClusterName=geomhairtest
SlurmctldHost=$node(127.0.0.1)
AuthType=auth/munge
AuthInfo=socket=$sockets/munge.sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmdSpoolDir=$work/spool
StateSaveLocation=$work/state
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"

slurmctld -c -f "$SLURM_CONF" > "$work/slurmctld.out" 2>&1 || skip "slurmctld does not start here: $(tail -n 1 "$work/slurmctld.out")"
slurmd -f "$SLURM_CONF" > "$work/slurmd.out" 2>&1 || skip "slurmd does not start here: $(tail -n 1 "$work/slurmd.out")"
up=""
for _ in $(seq 1 50); do
  if sinfo -h -N -o "%T" 2> /dev/null | grep -q "idle"; then up=1; break; fi
  sleep 0.2
done
[ -n "$up" ] || skip "the Slurm node does not come up here: $(sinfo -h -N -o '%T %E' 2>&1 | head -n 1); $(tail -n 1 "$work/slurmd.log" 2> /dev/null)"

# Three tiny synthetic scans.
mkdir -p "$work/scans"
for i in 1 2 3; do
  "$cli" synth --style wavy --seed $i --strands 300 --length short -o "$work/scans/scan0$i.hair" --scan "$work/scans/scan0$i.ply" \
    --voxel 0.008 --quiet || fail "synth"
done

# docs/cluster.md's script, with the tiny settings, 3 shards, 1 core and 300 MB each.
export GEOMHAIR="$cli" INPUTS="$work/scans" OUTDIR="$work/out" SHARDS=3
export GEOMHAIR_OPTIONS="--iterations 24 --milestones 16 --strands-per-iter 96 --latent-sizes 4,8,16 --resolution 24 --min-strands 600 --views 2 --view-size 96 --sample-pool 3000"
export OMP_WAIT_POLICY=PASSIVE
cd "$work" || fail "cd"
timeout 300 sbatch --wait --array=0-2 --cpus-per-task=1 --mem=300M --time=10 --output="$work/shard-%a.log" "$here/../../docs/slurm_batch.sh" \
  > "$work/sbatch.out" 2>&1 || { cat "$work/sbatch.out" "$work"/shard-*.log; fail "the job array failed"; }
cat "$work"/shard-*.log
"$cli" batch-summary "$work/out" || fail "batch-summary"
cat "$work/out/summary.csv"
done_count=$(grep -c ",done," "$work/out/summary.csv")
[ "$done_count" -eq 3 ] || fail "expected 3 scans done, got $done_count"
for i in 1 2 3; do
  n=$(grep -c "^== .* reconstruct on " "$work/out/scan0$i/batch.log")
  [ "$n" -eq 1 ] || fail "scan0$i was reconstructed $n times"
done
echo "slurm job array: 3 shards, 3 scans done once each"
