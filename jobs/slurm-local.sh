#!/usr/bin/env bash
# A real one-node Slurm on this machine, for testing the job scripts (ENVIRONMENT.md).
#
#   jobs/slurm-local.sh start    install slurmctld slurmd slurm-client munge if missing, write a
#                                slurm.conf for this host, start munged/slurmctld/slurmd, wait idle
#   jobs/slurm-local.sh stop     stop exactly the daemons `start` started (by PID), nothing else
#   jobs/slurm-local.sh env      print `export SLURM_CONF=...` for clients (sbatch, squeue, ...)
#
# State lives in $SOFTDECA_SLURM_DIR (default /tmp/softdeca-slurm): slurm.conf, logs, PID files.
# Needs root (daemons, apt-get). A munged that is already running is used and left alone.
set -euo pipefail
dir=${SOFTDECA_SLURM_DIR:-/tmp/softdeca-slurm}
conf=$dir/slurm.conf
packages=(slurmctld slurmd slurm-client munge)

install_missing() {
  local missing=() p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "[slurm-local] installing: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

write_conf() {
  local host cpus mem
  host=$(hostname -s)
  # slurmd -C prints this node's real layout ("NodeName=... CPUs=2 Boards=1 ... RealMemory=...").
  local node
  node=$(slurmd -C | head -n 1)
  mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<< "$node")
  node=$(sed "s/RealMemory=[0-9]*/RealMemory=$((mem * 9 / 10))/; s/NodeName=[^ ]*/NodeName=$host/" <<< "$node")
  # The controller runs as the invoking user, not "slurm": its state lives under the build
  # folder, which the slurm user may not reach (a clone in a 0700 mktemp -d folder, for one).
  cat > "$conf" <<CONF
# Written by jobs/slurm-local.sh for $host
ClusterName=softdecalocal
SlurmctldHost=$host(127.0.0.1)
SlurmUser=$(id -un)
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=pmix
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MailProg=/bin/true
KillWait=30
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pidfile
SlurmdPidFile=$dir/slurmd.pidfile
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
}

alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

start() {
  [ "$(id -u)" = 0 ] || { echo "[slurm-local] needs root" >&2; exit 1; }
  install_missing
  mkdir -p "$dir/spool"
  install -d -o slurm -g slurm "$dir/state"
  chown slurm:slurm "$dir"
  write_conf
  export SLURM_CONF=$conf
  if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    echo "[slurm-local] using the munged that is already running"
  else
    [ -f /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none; chown munge:munge /etc/munge/munge.key; chmod 400 /etc/munge/munge.key; }
    install -d -o munge -g munge /run/munge
    rm -f /run/munge/munged.pid
    runuser -u munge -- /usr/sbin/munged   # daemonises and writes /run/munge/munged.pid
    for _ in $(seq 1 50); do [ -s /run/munge/munged.pid ] && break; sleep 0.1; done
    cp /run/munge/munged.pid "$dir/munged.pid"
  fi
  if ! alive "$dir/slurmctld.pid"; then
    if (exec 3<>/dev/tcp/127.0.0.1/6817) 2>/dev/null; then
      echo "[slurm-local] another slurmctld already listens on port 6817 (not started by $dir); stop it first" >&2
      exit 1
    fi
    slurmctld -D -f "$conf" >"$dir/slurmctld.out" 2>&1 &
    echo $! > "$dir/slurmctld.pid"
  fi
  if ! alive "$dir/slurmd.pid"; then
    slurmd -D -f "$conf" >"$dir/slurmd.out" 2>&1 &
    echo $! > "$dir/slurmd.pid"
  fi
  for _ in $(seq 1 100); do
    if [ "$(sinfo -h -o %t 2>/dev/null | head -n 1)" = idle ]; then
      echo "[slurm-local] up: $(sinfo -h -o '%P %D %t %C' | head -n 1) (SLURM_CONF=$conf)"
      return 0
    fi
    sleep 0.2
  done
  echo "[slurm-local] slurm did not come up; logs in $dir" >&2
  tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
  exit 1
}

stop() {
  local name pidfile
  for name in slurmd slurmctld munged; do
    pidfile=$dir/$name.pid
    if alive "$pidfile"; then
      kill "$(cat "$pidfile")"
      for _ in $(seq 1 50); do alive "$pidfile" || break; sleep 0.1; done
      alive "$pidfile" && kill -9 "$(cat "$pidfile")"
      echo "[slurm-local] stopped $name (pid $(cat "$pidfile"))"
    fi
    rm -f "$pidfile"
  done
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  env) echo "export SLURM_CONF=$conf" ;;
  *) echo "usage: $0 start|stop|env" >&2; exit 2 ;;
esac
