#!/usr/bin/env bash
# A real single-node Slurm for tests (../shared/SLURM-NOTES.md): private munged, slurmctld and
# slurmd, all state under one folder.
#
#   scripts/slurm-local.sh start [STATE_DIR]   # prints `export SLURM_CONF=...`
#   scripts/slurm-local.sh stop  [STATE_DIR]
#
# STATE_DIR defaults to /tmp/slipmap-slurm. Needs the Debian packages slurm-wlm and munge, and root
# (the daemons run as root; any user may submit). Every client needs SLURM_CONF in its environment.
set -euo pipefail
cmd=${1:-}
state=${2:-/tmp/slipmap-slurm}
conf=$state/etc/slurm.conf

stop() {
  for p in slurmd slurmctld munged; do
    if [ -f "$state/run/$p.pid" ]; then
      kill "$(cat "$state/run/$p.pid")" 2>/dev/null || true
      rm -f "$state/run/$p.pid"
    fi
  done
  sleep 0.5
}

case "$cmd" in
start)
  command -v slurmctld >/dev/null || { echo "slurmctld not found: apt-get install slurm-wlm munge" >&2; exit 2; }
  stop
  rm -rf "$state"
  mkdir -p "$state"/{etc,run,log,spool/ctld,spool/d,munge}
  chmod 0755 "$state/munge" "$state/run"
  # munge: its own key, socket, pid and log (the socket folder must be 0755).
  dd if=/dev/urandom of="$state/etc/munge.key" bs=1024 count=1 status=none
  chmod 0400 "$state/etc/munge.key"
  munged --key-file="$state/etc/munge.key" --socket="$state/munge/munge.socket" \
         --pid-file="$state/run/munged.pid" --log-file="$state/log/munged.log" \
         --seed-file="$state/run/munge.seed" --force
  munge -n --socket="$state/munge/munge.socket" | unmunge --socket="$state/munge/munge.socket" >/dev/null
  node=$(hostname -s)
  mem=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -n1)
  cat > "$conf" <<EOF
ClusterName=slipmap
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$state/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
EnforcePartLimits=ALL
SchedulerParameters=batch_sched_delay=0
DependencyParameters=kill_invalid_depend
MailProg=/bin/true
StateSaveLocation=$state/spool/ctld
SlurmdSpoolDir=$state/spool/d
SlurmctldPidFile=$state/run/slurmctld.pid
SlurmdPidFile=$state/run/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=${mem:-1000} State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF=$conf
  slurmctld -f "$conf"
  for _ in $(seq 1 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.1; done
  slurmd -f "$conf" -N "$node"
  for _ in $(seq 1 100); do [ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" = idle ] && break; sleep 0.1; done
  [ "$(sinfo -h -n "$node" -o %T)" = idle ] || { echo "slurmd did not come up; see $state/log" >&2; exit 1; }
  echo "export SLURM_CONF=$conf"
  ;;
stop)
  stop
  ;;
*)
  echo "usage: $0 start|stop [STATE_DIR]" >&2
  exit 2
  ;;
esac
