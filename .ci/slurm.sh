# A one-node Slurm cluster on this machine for the sweep tests
# (docs/sweeps.md, "Slurm on one machine"). Sourced by .ci/run:
#
#   . .ci/slurm.sh && slurm_start && trap slurm_stop EXIT
#
# slurm_start installs Debian's slurm-wlm and munge when missing (as root),
# writes /etc/slurm/slurm.conf for this host with 2 CPUs, starts munged,
# slurmctld and slurmd unless they run already, and waits until the node
# is idle. slurm_stop stops the daemons it started, by their pid files.

SLURM_STARTED=""

slurm_start() {
    if ! command -v sbatch >/dev/null 2>&1 || ! [ -x /usr/sbin/slurmctld ] || ! [ -x /usr/sbin/munged ]; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
    fi
    local host mem
    host="$(hostname -s)"
    # RealMemory in MB, a little below what the machine has.
    mem="$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)"

    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge
    if ! [ -f /run/munge/munged.pid ] || ! kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null; then
        su -s /bin/sh munge -c /usr/sbin/munged
        SLURM_STARTED="munged $SLURM_STARTED"
    fi
    munge -n | unmunge >/dev/null

    mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
    chown slurm:slurm /var/spool/slurmctld /var/log/slurm
    cat >/etc/slurm/slurm.conf <<EOF
ClusterName=local
SlurmctldHost=$host
SlurmUser=slurm
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
# Jobs without --mem get 1 GB per CPU (without it one job takes the
# whole node's memory and array tasks run one at a time).
DefMemPerCPU=1024
NodeName=$host CPUs=2 RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
    if ! [ -f /run/slurmctld.pid ] || ! kill -0 "$(cat /run/slurmctld.pid)" 2>/dev/null; then
        /usr/sbin/slurmctld
        SLURM_STARTED="slurmctld $SLURM_STARTED"
        sleep 2
    fi
    if ! [ -f /run/slurmd.pid ] || ! kill -0 "$(cat /run/slurmd.pid)" 2>/dev/null; then
        /usr/sbin/slurmd
        SLURM_STARTED="slurmd $SLURM_STARTED"
    fi
    local i
    for i in $(seq 1 60); do
        if sinfo -h -N -o '%T' 2>/dev/null | grep -qx idle; then
            sinfo
            return 0
        fi
        sleep 1
    done
    echo "the Slurm node did not become idle in 60 s:" >&2
    sinfo >&2 || true
    return 1
}

slurm_stop() {
    local daemon pidfile
    for daemon in $SLURM_STARTED; do
        case "$daemon" in
        munged) pidfile=/run/munge/munged.pid ;;
        *) pidfile=/run/$daemon.pid ;;
        esac
        if [ -f "$pidfile" ]; then
            kill "$(cat "$pidfile")" 2>/dev/null || true
        fi
    done
    SLURM_STARTED=""
}
