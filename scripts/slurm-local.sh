#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for the sweep's SLURM test: Debian's slurm-wlm and
# munge through apt when missing, a munge key, munged, slurmctld and slurmd started, then wait
# until `sinfo` shows the node idle. Idempotent: a running cluster is left as it is.
#   bash scripts/slurm-local.sh          bring it up (exit 1 with the daemons' logs if it cannot)
#   bash scripts/slurm-local.sh --stop   stop the daemons this script started
# For a machine run as root without systemd or cgroup control (containers, CI VMs): process
# tracking by /proc, no task plugin, no accounting, the node's CPUs from nproc.
set -euo pipefail
state=/var/tmp/ivf-slurm
conf=/etc/slurm/slurm.conf
if [ "${1:-}" = "--stop" ]; then
    for d in slurmd slurmctld munged; do pkill -x "$d" 2>/dev/null || true; done
    exit 0
fi
if [ "$(id -u)" != 0 ]; then
    echo "slurm-local: needs root (it installs packages and starts daemons)" >&2
    exit 1
fi
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    echo "== installing slurm-wlm and munge" >&2
    export DEBIAN_FRONTEND=noninteractive
    (apt-get install -y -q slurm-wlm munge >/dev/null 2>&1) \
        || (apt-get update -q >/dev/null && apt-get install -y -q slurm-wlm munge >/dev/null)
fi
host=$(hostname)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
mkdir -p "$state"/{ctld,d} /etc/slurm /run/munge /var/log/munge /var/lib/munge
want="# Written by scripts/slurm-local.sh (a one-node cluster for the tests).
ClusterName=ivf-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=30
KillWait=5
MaxArraySize=100001
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP"
if [ -f "$conf" ] && ! head -1 "$conf" | grep -q "scripts/slurm-local.sh"; then
    echo "slurm-local: $conf exists and was not written by this script; not replaced" >&2
    exit 1
fi
if [ ! -f "$conf" ] || [ "$(cat "$conf")" != "$want" ]; then
    printf '%s\n' "$want" >"$conf"
    restart=1
fi
if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    mungekey -c -k /etc/munge/munge.key >/dev/null 2>&1 || mungekey -c
fi
chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
chmod 0700 /etc/munge
chmod 0400 /etc/munge/munge.key
if ! pgrep -x munged >/dev/null; then
    # munged refuses to run as root unless forced; the key and folders belong to munge.
    if id munge >/dev/null 2>&1; then
        su -s /bin/sh munge -c "/usr/sbin/munged" || /usr/sbin/munged --force
    else
        /usr/sbin/munged --force
    fi
fi
if [ "${restart:-0}" = 1 ]; then
    pkill -x slurmd 2>/dev/null || true
    pkill -x slurmctld 2>/dev/null || true
    sleep 1
fi
pgrep -x slurmctld >/dev/null || slurmctld
pgrep -x slurmd >/dev/null || slurmd
for _ in $(seq 1 60); do
    if sinfo -h -N -o '%T' 2>/dev/null | grep -qx idle; then
        echo "slurm-local: node $host idle ($cpus CPUs)" >&2
        exit 0
    fi
    # A node that came back after a restart is resumed.
    if sinfo -h -N -o '%T' 2>/dev/null | grep -Eq 'down|drain'; then
        scontrol update nodename="$host" state=resume 2>/dev/null || true
    fi
    sleep 1
done
echo "slurm-local: the node did not become idle within 60 s" >&2
sinfo -N -l >&2 || true
tail -20 "$state/slurmctld.log" "$state/slurmd.log" >&2 || true
exit 1
