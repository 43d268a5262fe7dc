#!/usr/bin/env bash
# A one-machine Slurm cluster for trying deploy/slurm/sweep.sbatch (and for tests/testsuite/slurm.rs):
# this host is both the controller and the only compute node, with all its CPUs, in one default
# partition, without accounting. For Debian (or a derivative), run as root, on a machine without
# systemd or with Slurm not managed by it: the daemons are started directly.
#
#   deploy/slurm/single-node.sh          install if missing, configure, start, wait until idle
#   deploy/slurm/single-node.sh stop     stop the daemons this script starts (by their PID files)
#
# What it does, each part skipped when already done (so a second run with the daemons up changes
# nothing):
#   1. installs slurm-wlm and munge with apt-get if a command of theirs is missing;
#   2. creates the MUNGE key /etc/munge/munge.key (mungekey -c, owned by munge, mode 0400);
#   3. writes /etc/slurm/slurm.conf for this host (`hostname -s`, `nproc` CPUs, the memory of
#      /proc/meminfo), refusing to replace a slurm.conf this script did not write;
#   4. starts munged (as the munge user), slurmctld and slurmd;
#   5. waits until `sinfo` reports the node idle, at most SLURM_START_TIMEOUT seconds (default 60);
#      on failure prints the node's state and the daemons' logs and exits 1.
# Environment: SLURM_START_TIMEOUT (s). Exit status: 0 when the node is idle, 1 otherwise, 2 for a
# usage error.
set -euo pipefail

conf_dir=/etc/slurm
conf=$conf_dir/slurm.conf
key=/etc/munge/munge.key
state_dir=/var/lib/slurm/slurmctld
spool_dir=/var/lib/slurm/slurmd
log_dir=/var/log/slurm
ctld_pid=/run/slurmctld.pid
slurmd_pid=/run/slurmd.pid
munge_pid=/run/munge/munged.pid
munge_log=/var/log/munge/munged.log
# The first line of the slurm.conf written here: a slurm.conf without it is not replaced.
marker="# Written by deploy/slurm/single-node.sh of usm-cli: a single-node cluster."
timeout=${SLURM_START_TIMEOUT:-60}

say() { printf 'single-node.sh: %s\n' "$*"; }
fail() {
    printf 'single-node.sh: error: %s\n' "$*" >&2
    exit 1
}

# Whether the daemon whose PID file is $1 runs, under the name $2 (a PID file left by a daemon
# that died may name another process since).
running() {
    local pid
    [[ -s $1 ]] || return 1
    pid=$(cat "$1")
    [[ $pid =~ ^[0-9]+$ && $(cat "/proc/$pid/comm" 2>/dev/null) == "$2" ]]
}

# Stops the daemon whose PID file is $1 (named $2), waiting up to 10 s for it to exit.
stop_daemon() {
    if ! running "$1" "$2"; then
        say "$2 is not running"
        return 0
    fi
    local pid
    pid=$(cat "$1")
    kill "$pid"
    for _ in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || {
            say "stopped $2 (pid $pid)"
            return 0
        }
        sleep 0.2
    done
    fail "$2 (pid $pid) did not exit within 10 s of SIGTERM"
}

# The end of each daemon's log, and what Slurm says of the node, for a failed start.
diagnose() {
    {
        echo "--- sinfo"
        timeout 10 sinfo -N -l 2>&1 || true
        echo "--- scontrol show node $host"
        timeout 10 scontrol show node "$host" 2>&1 || true
        for log in "$munge_log" "$log_dir/slurmctld.log" "$log_dir/slurmd.log"; do
            echo "--- last lines of $log"
            tail -n 25 "$log" 2>&1 || true
        done
    } >&2
}

case ${1:-start} in
start) ;;
stop)
    [[ $(id -u) == 0 ]] || fail "run as root (the daemons were started by root)"
    stop_daemon "$slurmd_pid" slurmd
    stop_daemon "$ctld_pid" slurmctld
    stop_daemon "$munge_pid" munged
    exit 0
    ;;
*)
    echo "usage: $0 [start|stop]" >&2
    exit 2
    ;;
esac

[[ $(id -u) == 0 ]] || fail "run as root: it installs packages, writes $conf and starts daemons"
if ! [[ $timeout =~ ^[1-9][0-9]*$ ]]; then
    echo "single-node.sh: error: SLURM_START_TIMEOUT must be a whole number of seconds (e.g. 60), not '$timeout'" >&2
    exit 2
fi

# 1. Packages.
missing=0
for cmd in munged mungekey slurmctld slurmd sinfo sbatch scontrol; do
    command -v "$cmd" >/dev/null || missing=1
done
if ((missing)); then
    command -v apt-get >/dev/null ||
        fail "Slurm or MUNGE is not installed and there is no apt-get to install them (a Debian machine is needed, or slurm-wlm and munge installed by hand)"
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q slurm-wlm munge
fi

# 2. The MUNGE key, which authenticates Slurm's messages (one key, this host only).
if [[ ! -s $key ]]; then
    say "creating the MUNGE key $key"
    mkdir -p "$(dirname "$key")"
    mungekey -c -k "$key"
fi
chown munge:munge "$key"
chmod 0400 "$key"

# 3. slurm.conf. The node's NodeName must be what slurmd finds for itself: the short host name.
host=$(hostname -s)
cpus=$(nproc)
mem_mib=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 }' /proc/meminfo)
[[ $mem_mib =~ ^[1-9][0-9]*$ ]] || fail "cannot read the memory size (MemTotal) from /proc/meminfo"
getent hosts "$host" >/dev/null ||
    fail "the host name '$host' does not resolve (add it to /etc/hosts): slurmd and slurmctld reach each other by it"
new_conf=$(
    cat <<EOF
$marker
ClusterName=usm
SlurmctldHost=$host
AuthType=auth/munge
SlurmUser=slurm
StateSaveLocation=$state_dir
SlurmdSpoolDir=$spool_dir
SlurmctldPidFile=$ctld_pid
SlurmdPidFile=$slurmd_pid
SlurmctldLogFile=$log_dir/slurmctld.log
SlurmdLogFile=$log_dir/slurmd.log
# No cgroups: processes tracked through /proc, tasks not bound to CPUs.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# CPUs are the consumable resource (memory is not: a job needs no --mem).
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
# No accounting database.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
# A node that went down (e.g. the machine restarted) comes back when its slurmd registers.
ReturnToService=2
NodeName=$host CPUs=$cpus RealMemory=$mem_mib State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
)
if [[ -e $conf && $(head -n 1 "$conf") != "$marker" ]]; then
    fail "$conf exists and was not written by this script: move it away to let the script write its own"
fi
conf_changed=0
if [[ ! -e $conf ]] || [[ $(cat "$conf") != "$new_conf" ]]; then
    say "writing $conf ($host: $cpus CPUs, $mem_mib MiB)"
    mkdir -p "$conf_dir"
    printf '%s\n' "$new_conf" >"$conf.tmp"
    chmod 0644 "$conf.tmp"
    mv "$conf.tmp" "$conf"
    conf_changed=1
fi
for dir in "$state_dir" "$spool_dir" "$log_dir"; do
    mkdir -p "$dir"
    chown slurm:slurm "$dir"
done

# 4. The daemons.
mkdir -p /run/munge
chown munge:munge /run/munge
chmod 0755 /run/munge
if running "$munge_pid" munged; then
    say "munged is running"
else
    say "starting munged"
    runuser -u munge -- munged
fi
munge -n | unmunge >/dev/null || {
    diagnose
    fail "munged does not answer: a credential made by munge -n does not decode"
}
if running "$ctld_pid" slurmctld; then
    say "slurmctld is running"
else
    say "starting slurmctld"
    slurmctld || {
        diagnose
        fail "slurmctld did not start"
    }
fi
if running "$slurmd_pid" slurmd; then
    say "slurmd is running"
else
    say "starting slurmd"
    slurmd || {
        diagnose
        fail "slurmd did not start"
    }
fi
if ((conf_changed)) && running "$ctld_pid" slurmctld; then
    # Daemons already up read the changed slurm.conf again.
    scontrol reconfigure || true
fi

# 5. Ready when the node is idle (or already running jobs).
deadline=$((SECONDS + timeout))
state=
while ((SECONDS < deadline)); do
    state=$(timeout 10 sinfo -h -n "$host" -o %T 2>/dev/null || true)
    case $state in
    idle | mixed | allocated | completing)
        say "node $host is $state: sbatch and srun work"
        exit 0
        ;;
    esac
    sleep 1
done
diagnose
fail "node $host is not idle after ${timeout} s (sinfo says '${state:-nothing}'); see the logs above"
