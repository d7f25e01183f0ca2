#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for trying the scripts in tools/slurm/ and for
# the test that runs them (tests/slurm.rs): munged, slurmctld and slurmd on localhost with a
# generated slurm.conf, every path (state, spool, pids, logs, munge socket) inside DIR.
#
#   tools/slurm/local_cluster.sh start DIR     # prints `export SLURM_CONF=DIR/slurm.conf`
#   tools/slurm/local_cluster.sh stop DIR      # stops the daemons it started, by pid
#
# Runs as root (SlurmUser=root), with Debian's munge key (/etc/munge/munge.key, from the
# `munge` package), ProctrackType=proctrack/linuxproc and TaskPlugin=task/none (no cgroups),
# one node with the machine's CPUs. Ports are chosen free at start.
set -euo pipefail
cmd="${1:?usage: local_cluster.sh start|stop DIR}"
dir="${2:?usage: local_cluster.sh start|stop DIR}"
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

stop() {
  # Daemons in the reverse order of their start; each by the pid it wrote.
  for name in slurmd slurmctld munged; do
    f="$dir/$name.pid"
    [ -s "$f" ] || continue
    pid=$(cat "$f")
    if kill -0 "$pid" 2>/dev/null; then
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$f"
  done
}

if [ "$cmd" = stop ]; then
  stop
  exit 0
fi
[ "$cmd" = start ] || { echo "unknown command $cmd (start or stop)" >&2; exit 2; }

for tool in munged slurmctld slurmd sbatch sinfo; do
  command -v "$tool" >/dev/null || { echo "$tool not found: apt-get install slurm-wlm munge" >&2; exit 3; }
done
[ "$(id -u)" = 0 ] || { echo "the local cluster runs as root (SlurmUser=root)" >&2; exit 3; }
key=/etc/munge/munge.key
[ -r "$key" ] || { echo "no munge key at $key (the munge package makes one)" >&2; exit 3; }

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()'; }
host=$(hostname -s)
cpus=$(nproc)
mkdir -p "$dir/state" "$dir/spool" "$dir/log" "$dir/munge"
chmod 700 "$dir/munge"
ctld_port=$(free_port); d_port=$(free_port)
while [ "$d_port" = "$ctld_port" ]; do d_port=$(free_port); done
cat > "$dir/slurm.conf" <<EOF
ClusterName=gasvdb-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

munged --force --socket="$dir/munge/munge.socket" --key-file="$key" \
  --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/munge/seed"
export SLURM_CONF="$dir/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
# Wait for the node to be up and idle.
for _ in $(seq 1 100); do
  state=$(sinfo -h -o '%T' 2>/dev/null | head -1 || true)
  case "$state" in idle*|mixed*|allocated*) break ;; esac
  sleep 0.2
done
case "$state" in
  idle*|mixed*|allocated*) ;;
  *) echo "the node did not come up (state \`$state\`); logs in $dir/log" >&2; stop; exit 1 ;;
esac
echo "export SLURM_CONF=$SLURM_CONF"
