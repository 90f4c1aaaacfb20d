#!/usr/bin/env bash
# A single-node Slurm on this machine, to try the farm scripts and to test them: Debian's
# slurmctld, slurmd and munge, started by hand (no systemd) with a private configuration, run
# directory and ports, so that it touches neither /etc/slurm nor a Slurm already running here.
#
#   farm/slurm/local-cluster.sh start    # installs the packages when missing (root, apt)
#   eval "$(farm/slurm/local-cluster.sh env)"   # SLURM_CONF for sbatch, squeue, scontrol …
#   farm/slurm/local-cluster.sh stop     # stops the daemons by their pid files and waits
#
# LUZ_SLURM_DIR (default /tmp/luz-slurm) holds the configuration, logs, state and pid files;
# LUZ_SLURM_PORT (default 16817) is slurmctld's port, slurmd uses the next one.
# What this avoids (each drains the node or stops a daemon): proctrack/cgroup and task/cgroup
# (no usable cgroups in containers: proctrack/linuxproc, task/none), a NodeName other than
# `hostname -s`, munged refusing its socket folder (--force), a restart before the old daemons
# have exited (stop waits for each pid).
set -euo pipefail
dir=${LUZ_SLURM_DIR:-/tmp/luz-slurm}
port=${LUZ_SLURM_PORT:-16817}
conf=$dir/slurm.conf

say() { echo "local-cluster: $*" >&2; }

install() {
  local missing=()
  command -v slurmctld >/dev/null || missing+=(slurmctld)
  command -v slurmd >/dev/null || missing+=(slurmd)
  command -v sbatch >/dev/null || missing+=(slurm-client)
  command -v munged >/dev/null || missing+=(munge)
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
    say "missing ${missing[*]}: install them (Debian: apt-get install ${missing[*]}) or run as root"
    exit 1
  fi
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  # policy-rc.d 101: packages must not start their daemons (this script starts its own).
  local policy=/usr/sbin/policy-rc.d created=
  if [ ! -e $policy ]; then printf '#!/bin/sh\nexit 101\n' >$policy; chmod +x $policy; created=1; fi
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  [ -n "$created" ] && rm -f $policy
  return 0
}

# Waits until the process of pid file $1 has exited (at most 20 s).
stop_pid() {
  local f=$1 pid
  [ -f "$f" ] || return 0
  pid=$(cat "$f")
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 200); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then say "pid $pid ($f) did not exit; killing it"; kill -9 "$pid" || true; fi
  fi
  rm -f "$f"
}

stop() {
  stop_pid "$dir/slurmd.pid"
  stop_pid "$dir/slurmctld.pid"
  stop_pid "$dir/munge/munged.pid"
  say "stopped"
}

start() {
  install
  if [ -f "$dir/slurmctld.pid" ] && kill -0 "$(cat "$dir/slurmctld.pid")" 2>/dev/null; then
    say "already running (stop it first)"; exit 1
  fi
  local host cpus
  host=$(hostname -s)
  cpus=$(nproc)
  mkdir -p "$dir"/{munge,state,spool,logs}
  chmod 700 "$dir/munge"
  [ -f "$dir/munge/munge.key" ] || dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$dir/munge/munge.key"
  munged --force --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed"
  cat >"$conf" <<CONF
ClusterName=luz
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/logs/slurmctld.log
SlurmdLogFile=$dir/logs/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=10
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=luz Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  # A fresh controller state each start (-c): no jobs from an earlier run.
  SLURM_CONF=$conf slurmctld -c -f "$conf"
  SLURM_CONF=$conf slurmd -f "$conf"
  export SLURM_CONF=$conf
  for _ in $(seq 100); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qx idle; then
      say "running: node $host ($cpus CPUs), SLURM_CONF=$conf"
      return 0
    fi
    sleep 0.2
  done
  say "the node did not come up; sinfo says: $(sinfo -h -o '%T %E' 2>&1)"
  tail -n 20 "$dir"/logs/*.log >&2 || true
  stop
  exit 1
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  env) echo "export SLURM_CONF=$conf" ;;
  status) SLURM_CONF=$conf sinfo ;;
  *) echo "usage: $0 start|stop|env|status" >&2; exit 2 ;;
esac
