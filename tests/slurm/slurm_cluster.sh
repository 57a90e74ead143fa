# A single-node Slurm cluster on localhost for tests, started without systemd: munged with its own
# key and socket, slurmctld and slurmd with a generated slurm.conf, everything under one scratch
# folder. Source this file, then:
#   slurm_cluster_start SCRATCH   # exports SLURM_CONF; returns once the node is idle
#   slurm_cluster_stop            # stops the daemons it started, by the pids in their pid files
# Ports: BACSIM_SLURM_PORT (slurmctld, default 16817) and the next one (slurmd).

slurm_cluster_have_binaries() {
  local b
  for b in munged mungekey slurmctld slurmd sbatch squeue sinfo scontrol; do
    command -v "$b" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin" command -v "$b" >/dev/null 2>&1 || {
      echo "$b"
      return 1
    }
  done
  return 0
}

slurm_cluster_start() {
  SLURM_SCRATCH="$1"
  local port="${BACSIM_SLURM_PORT:-16817}"
  local node
  node="$(hostname -s)"
  export PATH="$PATH:/usr/sbin"
  mkdir -p "$SLURM_SCRATCH"/{munge,spool/ctld,spool/d,log,run}
  chmod 700 "$SLURM_SCRATCH/munge"
  mungekey -c -b 1024 -k "$SLURM_SCRATCH/munge/munge.key" -f
  chmod 600 "$SLURM_SCRATCH/munge/munge.key"
  munged -f --key-file="$SLURM_SCRATCH/munge/munge.key" --socket="$SLURM_SCRATCH/munge/munge.socket" \
    --pid-file="$SLURM_SCRATCH/run/munged.pid" --log-file="$SLURM_SCRATCH/log/munged.log" \
    --seed-file="$SLURM_SCRATCH/munge/munged.seed"
  cat >"$SLURM_SCRATCH/slurm.conf" <<CONF
ClusterName=bacsimtest
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SLURM_SCRATCH/munge/munge.socket
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$SLURM_SCRATCH/spool/ctld
SlurmdSpoolDir=$SLURM_SCRATCH/spool/d
SlurmctldPidFile=$SLURM_SCRATCH/run/slurmctld.pid
SlurmdPidFile=$SLURM_SCRATCH/run/slurmd.pid
SlurmctldLogFile=$SLURM_SCRATCH/log/slurmctld.log
SlurmdLogFile=$SLURM_SCRATCH/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerParameters=sched_interval=1
MinJobAge=5
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=2048 State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
  export SLURM_CONF="$SLURM_SCRATCH/slurm.conf"
  slurmctld -f "$SLURM_CONF"
  slurmd -f "$SLURM_CONF"
  local i
  for i in $(seq 1 60); do
    if sinfo -h -o '%t' 2>/dev/null | grep -qx 'idle'; then return 0; fi
    sleep 0.5
  done
  echo "slurm_cluster_start: node $node not idle after 30 s; sinfo: $(sinfo 2>&1)" >&2
  tail -n 20 "$SLURM_SCRATCH/log/slurmctld.log" "$SLURM_SCRATCH/log/slurmd.log" >&2 2>/dev/null
  return 1
}

# Stops each daemon by the pid in its pid file (never by name) and waits for it to go.
slurm_cluster_stop() {
  [ -n "${SLURM_SCRATCH:-}" ] || return 0
  local f pid i
  for f in slurmd slurmctld munged; do
    [ -f "$SLURM_SCRATCH/run/$f.pid" ] || continue
    pid="$(cat "$SLURM_SCRATCH/run/$f.pid")"
    [ -n "$pid" ] || continue
    kill "$pid" 2>/dev/null || continue
    for i in $(seq 1 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -9 "$pid" 2>/dev/null || true
  done
}

# Waits until job ID has left the queue (no accounting: squeue is the only source).
slurm_wait_job() {
  local id="$1" timeout_s="$2" t=0
  while [ -n "$(squeue -j "$id" -h 2>/dev/null)" ]; do
    sleep 1
    t=$((t + 1))
    if [ "$t" -ge "$timeout_s" ]; then
      echo "job $id still queued or running after $timeout_s s: $(squeue -j "$id" 2>&1)" >&2
      return 1
    fi
  done
}
