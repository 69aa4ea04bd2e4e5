# shellcheck shell=bash
# A single-node Slurm cluster on loopback for the tests (tests/slurm.rs), without systemd:
# munged, slurmctld and slurmd run in the foreground as children of the shell that sources this
# file, so `slurm_down` can stop them by process id and wait for them. Debian's slurm-wlm 22.05
# and munge, installed from apt when missing.
#
#   . .ci/slurm.sh; trap slurm_down EXIT; slurm_up
#
# Exports SLURM_CONF (the clients read it) and ADCS_SLURM_DIR (state, spool, logs, job
# completion log). Sizing: one node with every CPU of this machine, one partition `ci`, the
# backfill scheduler polling every second so short array tasks start at once.

ADCS_SLURM_DIR=${ADCS_SLURM_DIR:-$(mktemp -d /tmp/adcs-slurm.XXXXXX)}
ADCS_SLURM_PIDS=""

slurm_install() {
  command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null &&
    return 0
  echo "installing slurm-wlm and munge from apt"
  export DEBIAN_FRONTEND=noninteractive
  # A fresh machine may have no package lists yet: update only when the install cannot find them.
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null 2>&1 || {
    apt-get update -qq >/dev/null &&
      apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
  }
}

# Prints the daemons' logs (on a failed start-up).
slurm_logs() {
  local f
  for f in "$ADCS_SLURM_DIR"/log/*; do
    [ -s "$f" ] && { echo "--- $f"; tail -n 40 "$f"; }
  done >&2
}

slurm_up() {
  local d=$ADCS_SLURM_DIR node cpus mem_mb state i
  slurm_install || { echo "slurm: installing slurm-wlm/munge failed" >&2; return 1; }
  node=$(hostname -s)
  cpus=$(nproc)
  # Declare the memory (Slurm assumes 1 MB otherwise and refuses any `--mem` request): 90 % of RAM.
  mem_mb=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
  rm -rf "$d" && mkdir -p "$d"/state "$d"/spool "$d"/log
  # slurmctld must resolve its own host name; a CI container may not know it.
  getent hosts "$node" >/dev/null || echo "127.0.0.1 $node" >>/etc/hosts

  # munge: a key (created once per machine) and the daemon, unless one already answers.
  if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --force >/dev/null
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
  fi
  install -d -o munge -g munge -m 0755 /run/munge
  if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
    setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground \
      >"$d/log/munged.out" 2>&1 &
    ADCS_SLURM_PIDS="$ADCS_SLURM_PIDS $!"
    for i in $(seq 100); do
      munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 && break
      sleep 0.05
    done
  fi

  cat >"$d/slurm.conf" <<CONF
ClusterName=adcs-ci
SlurmctldHost=$node(127.0.0.1)
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1,sched_interval=1
JobCompType=jobcomp/filetxt
JobCompLoc=$d/jobcomp.txt
MpiDefault=none
MailProg=/bin/true
MaxArraySize=1001
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
ReturnToService=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$d/slurm.conf" ADCS_SLURM_DIR="$d"
  # -D: foreground (our child); -c: clear any saved state.
  slurmctld -D -c -f "$SLURM_CONF" >"$d/log/slurmctld.out" 2>&1 &
  ADCS_SLURM_PIDS="$ADCS_SLURM_PIDS $!"
  slurmd -D -f "$SLURM_CONF" >"$d/log/slurmd.out" 2>&1 &
  ADCS_SLURM_PIDS="$ADCS_SLURM_PIDS $!"
  for i in $(seq 150); do
    # `|| true`: under `set -e` a failing sinfo (controller not up yet) must not end the script.
    state=$(sinfo -h -N -o '%T' 2>/dev/null | head -n 1) || true
    [ "$state" = idle ] && { echo "slurm: node $node idle with $cpus CPUs, $mem_mb MB"; return 0; }
    sleep 0.2
  done
  echo "slurm: the node never became idle (state: ${state:-none})" >&2
  slurm_logs
  return 1
}

# Cancels every job, stops the daemons this shell started, by process id, and waits for them.
slurm_down() {
  local p
  [ -n "$ADCS_SLURM_PIDS" ] || return 0
  scancel --user="$(id -un)" 2>/dev/null || true
  for p in $ADCS_SLURM_PIDS; do kill "$p" 2>/dev/null || true; done
  for p in $ADCS_SLURM_PIDS; do wait "$p" 2>/dev/null || true; done
  ADCS_SLURM_PIDS=""
  echo "slurm: daemons stopped"
}
