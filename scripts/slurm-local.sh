#!/usr/bin/env bash
# A single-node Slurm cluster on localhost from Debian's packages (slurm-wlm, munge), for the
# farm tests and for trying `lensmap farm slurm --submit` on one machine. As root.
#
#   scripts/slurm-local.sh start    starts munged, slurmctld and slurmd (nothing when they run)
#                                   and prints `export SLURM_CONF=...` on stdout, so
#                                   eval "$(scripts/slurm-local.sh start)" sets up the shell
#   scripts/slurm-local.sh stop     stops the three daemons (by their pid files)
#   scripts/slurm-local.sh status   exit 0 when the controller answers and the node is up
#
# Everything (configuration, munge key and socket, state, spool, logs, pid files) lives in
# $LENSMAP_SLURM_DIR (default /tmp/lensmap-slurm); /etc is not touched. proctrack/linuxproc and
# task/none: no cgroups. One partition `local` holding this machine with the CPUs and memory
# `slurmd -C` reports.
set -euo pipefail

dir=${LENSMAP_SLURM_DIR:-/tmp/lensmap-slurm}
conf=$dir/slurm.conf
export SLURM_CONF=$conf

log() { echo "slurm-local: $*" >&2; }

alive() {  # alive PIDFILE: the process of the pid file runs
  [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null
}

node_up() {
  scontrol ping >/dev/null 2>&1 || return 1
  local state
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n1)
  [[ "$state" =~ ^(idle|mixed|allocated|completing) ]]
}

write_conf() {
  local node host
  host=$(hostname -s)
  # "NodeName=vm CPUs=2 Boards=1 ... RealMemory=24105": this machine as slurmd sees it.
  node=$(slurmd -C | head -n1)
  cat >"$conf" <<EOF
# Written by lensmap scripts/slurm-local.sh: a single-node cluster on localhost.
ClusterName=lensmap
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket.2
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
SchedulerType=sched/backfill
# (Start jobs as soon as they can: the default batch_sched_delay is 3 s.)
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,bf_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
KillWait=5
MinJobAge=600
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=${LENSMAP_SLURMCTLD_PORT:-6817}
SlurmdPort=${LENSMAP_SLURMD_PORT:-6818}
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  [ "$(id -u)" = 0 ] || { log "run as root (slurmd runs jobs as their users)"; exit 1; }
  for tool in munged mungekey slurmctld slurmd scontrol sinfo; do
    command -v "$tool" >/dev/null || { log "$tool not found: apt-get install slurm-wlm munge"; exit 1; }
  done
  if alive "$dir/munged.pid" && alive "$dir/slurmctld.pid" && alive "$dir/slurmd.pid" && node_up; then
    log "running ($conf)"
    echo "export SLURM_CONF=$conf"
    return
  fi
  mkdir -p "$dir"/{munge,state,spool,log}
  chmod 755 "$dir" "$dir/munge"  # (munged: its socket folder executable for all)
  write_conf  # (anew: a daemon is down, so the configuration may change)
  if ! alive "$dir/munged.pid"; then
    [ -s "$dir/munge/munge.key" ] || mungekey -c -f -k "$dir/munge/munge.key" >&2
    chmod 600 "$dir/munge/munge.key"
    munged --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket.2" \
      --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" \
      --seed-file="$dir/munge/munged.seed" >&2
  fi
  alive "$dir/slurmctld.pid" || slurmctld >&2
  alive "$dir/slurmd.pid" || slurmd >&2
  # Up within 60 s: the controller answers and the node registered.
  for _ in $(seq 120); do
    if node_up; then
      log "up: $(sinfo -h -o '%P %D nodes %c CPUs %T')"
      echo "export SLURM_CONF=$conf"
      return
    fi
    sleep 0.5
  done
  log "the cluster did not come up; see $dir/log"
  sinfo -N -l >&2 || true
  exit 1
}

stop() {
  local name pid
  for name in slurmd slurmctld munged; do
    if alive "$dir/$name.pid"; then
      pid=$(cat "$dir/$name.pid")
      kill "$pid"
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      log "stopped $name ($pid)"
    fi
  done
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) node_up ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
