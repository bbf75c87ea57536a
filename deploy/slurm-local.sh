#!/bin/bash
# A single-node Slurm on this machine, for the Slurm executor's tests and for trying it out
# (issue 15): munged, slurmctld and slurmd from Debian 12's slurm-wlm and munge packages, with a
# generated slurm.conf under a state folder of its own. Run as root (CI runs it so). Addresses are
# 127.0.0.1, so the host name need not resolve.
#
#   deploy/slurm-local.sh start   install the packages if missing, write the configuration, start the
#                                 daemons and wait until the node takes jobs
#   deploy/slurm-local.sh stop    stop the daemons this script started (the state folder stays)
#   deploy/slurm-local.sh env     print the line to eval: SLURM_CONF=DIR/slurm.conf
#   deploy/slurm-local.sh status  sinfo and squeue of this cluster
#
# QDSTAR_SLURM_DIR (default /tmp/qdstar-slurm) holds slurm.conf, the daemons' state, spool, logs and
# pid files. The ports are 6917 (slurmctld) and 6918 (slurmd), away from a real cluster's 6817/6818.
# ProctrackType=proctrack/linuxproc and TaskPlugin=task/none need no cgroups, so this works in a
# container. One node with this machine's CPUs and memory, one partition ("local", the default).
set -euo pipefail

DIR=${QDSTAR_SLURM_DIR:-/tmp/qdstar-slurm}
CONF=$DIR/slurm.conf
NODE=$(hostname -s)

die() { echo "slurm-local: $*" >&2; exit 1; }

install_packages() {
  command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null &&
    command -v munged >/dev/null && return 0
  [ "$(id -u)" = 0 ] || die "slurm-wlm and munge are not installed; as root: apt-get install slurm-wlm munge"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends slurm-wlm munge >/dev/null
}

write_conf() {
  mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log"
  local cpus mem
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.9}' /proc/meminfo)
  cat >"$CONF" <<EOF
# Written by deploy/slurm-local.sh: a single-node cluster on $NODE.
ClusterName=qdstar-local
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=6917
SlurmdPort=6918
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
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
# A job the controller hears nothing of for this long is given up on; kills are quick.
SlurmdTimeout=30
KillWait=5
MinJobAge=300
# Schedule a batch job at the controller's next pass, not up to 3 s later (the default delay, for
# sites that take thousands of submissions a second).
SchedulerParameters=batch_sched_delay=0
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
  if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then return 0; fi
  mkdir -p /run/munge /var/lib/munge /var/log/munge /etc/munge
  [ -s /etc/munge/munge.key ] || { dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none; }
  chown munge:munge /run/munge /var/lib/munge /var/log/munge /etc/munge /etc/munge/munge.key
  chmod 0700 /etc/munge
  chmod 0400 /etc/munge/munge.key
  su -s /bin/sh munge -c /usr/sbin/munged
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return 0; sleep 0.1; done
  die "munged did not start (see /var/log/munge/munged.log)"
}

running() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

start() {
  [ "$(id -u)" = 0 ] || die "start needs root (the daemons run as root here)"
  install_packages
  write_conf
  start_munge
  export SLURM_CONF=$CONF
  running "$DIR/slurmctld.pid" || slurmctld -f "$CONF"
  running "$DIR/slurmd.pid" || slurmd -f "$CONF"
  local state=""
  for _ in $(seq 300); do
    state=$(sinfo -h -N -o %T 2>/dev/null || true)
    case "$state" in
      idle|mixed|allocated)
        echo "slurm-local: node $NODE is $state; eval \"\$($0 env)\" to use it" >&2
        return 0 ;;
      down*|drain*)  # left so by an earlier run: back to service
        scontrol update NodeName="$NODE" State=RESUME 2>/dev/null || true ;;
    esac
    sleep 0.2
  done
  die "the node did not become idle in 60 s (state '${state:-?}'; logs in $DIR/log)"
}

stop() {
  export SLURM_CONF=$CONF
  for d in slurmd slurmctld; do
    if running "$DIR/$d.pid"; then
      local pid
      pid=$(cat "$DIR/$d.pid")
      kill "$pid"
      for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$DIR/$d.pid"
  done
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  env) echo "SLURM_CONF=$CONF; export SLURM_CONF" ;;
  status) export SLURM_CONF=$CONF; sinfo; squeue ;;
  *) echo "usage: $0 start|stop|env|status" >&2; exit 2 ;;
esac
