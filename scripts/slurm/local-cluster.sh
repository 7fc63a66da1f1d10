#!/bin/bash
# A one-node Slurm cluster on this machine, to test scripts/slurm/sweep.sbatch
# on the real programs (tests/external/slurm/slurm_sweep_test.sh). Debian, as root, no
# systemd and no cgroups needed: it works in a container or a small VM.
#
#   scripts/slurm/local-cluster.sh          # install, configure, start, wait for the node
#   scripts/slurm/local-cluster.sh --status # only say whether it is up (exit 1 if not)
#   scripts/slurm/local-cluster.sh --stop   # stop slurmd, slurmctld and munged
#
# What it does, each step only when needed (so a second run only checks):
#   1. installs Debian's slurm-wlm and munge with apt-get (skipped when they
#      are installed already);
#   2. makes the munge key if there is none, and writes a minimal slurm.conf:
#      this host as the only node (CPUs from nproc, its real memory), one
#      partition "debug", select/cons_tres with CR_CPU, proctrack/linuxproc
#      and task/none (no cgroups), no accounting. A slurm.conf that this
#      script did not write is never overwritten: it stops with an error;
#   3. starts munged, slurmctld and slurmd directly (they daemonize) when they
#      are not running, e.g. after one died; restarts the two Slurm daemons
#      when slurm.conf changed (a new memory size or CPU count);
#   4. waits (at most LOCAL_CLUSTER_TIMEOUT seconds, default 60) until sinfo
#      shows the node idle (or busy with jobs) and prints one status line.
#
# Its state is in Debian's usual places:
#   /etc/slurm/slurm.conf                        the config (marked as ours)
#   /etc/munge/munge.key                         the munge key
#   /var/lib/slurm/slurmctld, /var/lib/slurm/slurmd   state and spool
#   /var/log/slurm/slurmctld.log, slurmd.log, /var/log/munge/munged.log
#   /run/slurm/slurmctld.pid, slurmd.pid, /run/munge/munged.pid
# `--stop` ends the three daemons by the pids in those files; the packages,
# the config and the state stay (remove /var/lib/slurm/slurmctld/* for a
# fresh controller state).
set -euo pipefail
# The daemons live in sbin, which a CI runner's PATH may leave out.
export PATH=$PATH:/usr/local/sbin:/usr/sbin:/sbin

CONF_DIR=/etc/slurm
CONF=$CONF_DIR/slurm.conf
MARKER='# Written by vibrotriax scripts/slurm/local-cluster.sh'
STATE_DIR=/var/lib/slurm
LOG_DIR=/var/log/slurm
RUN_DIR=/run/slurm
MUNGE_KEY=/etc/munge/munge.key
MUNGE_RUN=/run/munge
MUNGE_PID=$MUNGE_RUN/munged.pid
CTLD_PID=$RUN_DIR/slurmctld.pid
SLURMD_PID=$RUN_DIR/slurmd.pid
PARTITION=debug
TIMEOUT=${LOCAL_CLUSTER_TIMEOUT:-60}

say() { printf 'local-cluster: %s\n' "$*"; }
die() {
    printf 'local-cluster: error: %s\n' "$*" >&2
    exit 1
}

# Whether process $1 is alive (not a zombie) and is program $2.
is_running() {
    local status
    status=$(awk '/^Name:/ { n = $2 } /^State:/ { s = $2 } END { print n, s }' \
        "/proc/$1/status" 2>/dev/null) || return 1
    [[ $status == "$2 "[^Z]* ]]
}

# The pid in file $1 if that process is alive and is program $2.
alive_pid() {
    local file=$1 name=$2 pid
    [[ -r $file ]] || return 1
    pid=$(tr -dc '0-9' <"$file")
    [[ -n $pid ]] && is_running "$pid" "$name" || return 1
    printf '%s\n' "$pid"
}

# Ends the daemon of pid file $1 (program $2), waiting at most 20 s.
stop_daemon() {
    local file=$1 name=$2 pid i
    if ! pid=$(alive_pid "$file" "$name"); then
        say "$name is not running"
        return 0
    fi
    kill -TERM "$pid"
    for ((i = 0; i < 200; i++)); do
        is_running "$pid" "$name" || break
        sleep 0.1
    done
    if is_running "$pid" "$name"; then
        say "$name (pid $pid) did not stop within 20 s; sending SIGKILL"
        kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$file"
    say "stopped $name (pid $pid)"
}

# Starts a daemon by command "$@" (it daemonizes and writes pid file $1,
# program name $2), then waits at most 15 s for its pid file.
start_daemon() {
    local file=$1 name=$2 log=$3 pid i
    shift 3
    "$@" || die "could not start $name ($*); see $log"
    for ((i = 0; i < 150; i++)); do
        if pid=$(alive_pid "$file" "$name"); then
            say "started $name (pid $pid)"
            return 0
        fi
        sleep 0.1
    done
    [[ -r $log ]] && tail -n 20 "$log" >&2
    die "$name did not come up within 15 s (no live pid in $file); see $log"
}

packages_installed() {
    local p status
    for p in slurm-wlm munge; do
        status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null) || return 1
        [[ $status == "install ok installed" ]] || return 1
    done
    command -v slurmctld >/dev/null && command -v slurmd >/dev/null &&
        command -v munged >/dev/null && command -v sinfo >/dev/null
}

install_packages() {
    if packages_installed; then
        return 0
    fi
    local t0=$SECONDS
    say "installing slurm-wlm and munge with apt-get"
    # Waits for another apt/dpkg run to release its locks instead of failing.
    apt-get -o DPkg::Lock::Timeout=600 update
    DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y \
        --no-install-recommends slurm-wlm munge
    packages_installed || die "slurm-wlm or munge is still not installed after apt-get"
    say "apt-get took $((SECONDS - t0)) s"
}

setup_munge() {
    id munge >/dev/null 2>&1 || die "there is no user 'munge' (the munge package makes it)"
    install -d -m 0700 -o munge -g munge /etc/munge /var/lib/munge
    install -d -m 0700 -o munge -g munge /var/log/munge
    install -d -m 0755 -o munge -g munge "$MUNGE_RUN"
    if [[ ! -s $MUNGE_KEY ]]; then
        say "making $MUNGE_KEY"
        if command -v mungekey >/dev/null; then
            mungekey --create --keyfile="$MUNGE_KEY"
        else
            dd if=/dev/urandom of="$MUNGE_KEY" bs=1024 count=1 status=none
        fi
    fi
    chown munge:munge "$MUNGE_KEY"
    chmod 0400 "$MUNGE_KEY"
}

start_munge() {
    if alive_pid "$MUNGE_PID" munged >/dev/null; then
        return 0
    fi
    rm -f "$MUNGE_PID"
    start_daemon "$MUNGE_PID" munged /var/log/munge/munged.log \
        runuser -u munge -- munged
    local i
    for ((i = 0; i < 50; i++)); do
        if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
            return 0
        fi
        sleep 0.1
    done
    die "munged runs but 'munge -n | unmunge' fails; see /var/log/munge/munged.log"
}

# RealMemory in MB as slurmd itself measures it (slurmd -C), else from
# /proc/meminfo; slurmd drains a node that has less than its RealMemory.
real_memory_mb() {
    local mem
    mem=$(slurmd -C 2>/dev/null | tr ' ' '\n' | sed -n 's/^RealMemory=//p' | head -n 1)
    if [[ ! $mem =~ ^[0-9]+$ ]]; then
        mem=$(awk '/^MemTotal:/ { print int($2 / 1024) }' /proc/meminfo)
    fi
    printf '%s\n' "$mem"
}

# Prints the slurm.conf for this machine (same machine, same text).
make_conf() {
    local node=$1 cpus=$2 mem=$3
    cat <<EOF
$MARKER
# (a one-node test cluster; rewritten by it when the machine changes).
ClusterName=vibrotriax-local
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
MailProg=/bin/true
# No systemd, no cgroups: processes are tracked by their parent pids.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
# No accounting.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
# Seconds between SIGTERM and SIGKILL when a job is cancelled or times out.
KillWait=30
MinJobAge=300
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$STATE_DIR/slurmctld
SlurmdSpoolDir=$STATE_DIR/slurmd
SlurmctldPidFile=$CTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$node CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=$PARTITION Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
}

# Writes slurm.conf if it differs; returns 0 if it changed, 1 if not.
write_conf() {
    local node=$1 new
    new=$(make_conf "$node" "$(nproc)" "$(real_memory_mb)")
    if [[ -e $CONF ]]; then
        if [[ $(head -n 1 "$CONF") != "$MARKER" ]]; then
            die "$CONF exists and was not written by this script; not touching it"
        fi
        if [[ $(cat "$CONF") == "$new" ]]; then
            return 1
        fi
    fi
    install -d -m 0755 "$CONF_DIR"
    printf '%s\n' "$new" >"$CONF.tmp"
    chmod 0644 "$CONF.tmp"
    mv -f "$CONF.tmp" "$CONF"
    say "wrote $CONF"
    return 0
}

node_state() {
    sinfo -h -N -n "$1" -p "$PARTITION" -o '%T' 2>/dev/null | head -n 1
}

wait_for_node() {
    local node=$1 state='' i resumed=0
    for ((i = 0; i < TIMEOUT * 2; i++)); do
        state=$(node_state "$node") || state=''
        case $state in
        idle | mixed | allocated | completing)
            printf '%s\n' "$state"
            return 0
            ;;
        drained | draining | down)
            # Left down or drained by an earlier run (e.g. a daemon killed);
            # slurmd is up again, so put it back into service once.
            if ((resumed == 0 && i >= 6)); then
                scontrol update NodeName="$node" State=RESUME >/dev/null 2>&1 || true
                resumed=1
            fi
            ;;
        esac
        sleep 0.5
    done
    {
        printf 'local-cluster: error: node %s is not idle after %s s (sinfo says "%s")\n' \
            "$node" "$TIMEOUT" "${state:-nothing}"
        sinfo -N -l 2>&1 || true
        scontrol show node "$node" 2>&1 | grep -i -E 'State|Reason' || true
        echo "--- tail of $LOG_DIR/slurmctld.log"
        tail -n 15 "$LOG_DIR/slurmctld.log" 2>/dev/null || true
        echo "--- tail of $LOG_DIR/slurmd.log"
        tail -n 15 "$LOG_DIR/slurmd.log" 2>/dev/null || true
    } >&2
    exit 1
}

status_line() {
    local node=$1 state=$2 version
    version=$(sinfo --version 2>/dev/null || echo 'slurm ?')
    say "up: node $node $state, $(nproc) CPUs, $(real_memory_mb) MB, partition $PARTITION;" \
        "munged $(alive_pid "$MUNGE_PID" munged), slurmctld $(alive_pid "$CTLD_PID" slurmctld)," \
        "slurmd $(alive_pid "$SLURMD_PID" slurmd) ($version)"
}

main() {
    local action=start
    case ${1:-} in
    '') ;;
    --stop) action=stop ;;
    --status) action=status ;;
    -h | --help)
        sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
        return 0
        ;;
    *) die "unknown argument '$1' (use --stop, --status or nothing)" ;;
    esac
    [[ $(id -u) -eq 0 ]] || die "run this as root"
    local node
    node=$(hostname -s)

    if [[ $action == stop ]]; then
        stop_daemon "$SLURMD_PID" slurmd
        stop_daemon "$CTLD_PID" slurmctld
        stop_daemon "$MUNGE_PID" munged
        return 0
    fi
    if [[ $action == status ]]; then
        packages_installed || die "slurm-wlm/munge are not installed"
        alive_pid "$MUNGE_PID" munged >/dev/null || die "munged is not running"
        alive_pid "$CTLD_PID" slurmctld >/dev/null || die "slurmctld is not running"
        alive_pid "$SLURMD_PID" slurmd >/dev/null || die "slurmd is not running"
        local state
        state=$(node_state "$node")
        case $state in
        idle | mixed | allocated | completing) status_line "$node" "$state" ;;
        *) die "node $node is '${state:-unknown}', not idle" ;;
        esac
        return 0
    fi

    local t0=$SECONDS changed=0
    install_packages
    setup_munge
    install -d -m 0755 "$RUN_DIR" "$LOG_DIR" "$STATE_DIR"
    install -d -m 0700 "$STATE_DIR/slurmctld"
    install -d -m 0755 "$STATE_DIR/slurmd"
    if write_conf "$node"; then
        changed=1
    fi
    start_munge

    local pid
    if ((changed)); then
        # A changed node definition needs both daemons restarted.
        if pid=$(alive_pid "$SLURMD_PID" slurmd); then
            say "slurm.conf changed: restarting slurmd (pid $pid)"
            stop_daemon "$SLURMD_PID" slurmd
        fi
        if pid=$(alive_pid "$CTLD_PID" slurmctld); then
            say "slurm.conf changed: restarting slurmctld (pid $pid)"
            stop_daemon "$CTLD_PID" slurmctld
        fi
    fi
    if ! alive_pid "$CTLD_PID" slurmctld >/dev/null; then
        rm -f "$CTLD_PID"
        start_daemon "$CTLD_PID" slurmctld "$LOG_DIR/slurmctld.log" slurmctld
    fi
    if ! alive_pid "$SLURMD_PID" slurmd >/dev/null; then
        rm -f "$SLURMD_PID"
        start_daemon "$SLURMD_PID" slurmd "$LOG_DIR/slurmd.log" slurmd
    fi

    local state
    state=$(wait_for_node "$node")
    status_line "$node" "$state"
    say "ready in $((SECONDS - t0)) s"
}

main "$@"
