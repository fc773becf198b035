#!/usr/bin/env bash
# deploy/slurm/local-cluster.sh -- a real single-node Slurm cluster (Debian 12's
# slurm-wlm 22.05 and munge) with every file under one folder, for the tests
# and for trying the Slurm executor on a laptop.
#
#   bash deploy/slurm/local-cluster.sh up DIR      # start; prints export lines
#   eval "$(bash deploy/slurm/local-cluster.sh up DIR)"
#   bash deploy/slurm/local-cluster.sh down DIR    # cancel every job, stop the daemons
#   bash deploy/slurm/local-cluster.sh status DIR  # the daemons' pids and the node state
#   bash deploy/slurm/local-cluster.sh start-slurmd DIR   # (tests) start slurmd again
#                                                         # after it was killed
#
# Needs root: it installs munge slurmctld slurmd slurm-client when missing, runs
# munged as the user munge and slurmd as root (SlurmUser=root).  Ports: Slurm's
# own 6817 (slurmctld) and 6818 (slurmd) when they are free, else the first free
# pair from 16817/16818 on (SlurmctldPort/SlurmdPort in slurm.conf), so that two
# clusters of two test runs on one machine do not collide.
#
# Layout of DIR (wiped by `up`, so slurmctld never recovers old jobs):
#   DIR/etc/slurm.conf     SLURM_CONF for every daemon, client and job
#   DIR/munge/             munge key, socket, pid, log (mode 711, owner munge);
#                          when the user munge cannot reach DIR (a parent of mode
#                          700, as `mktemp -d` makes), a folder
#                          /run/dustdem-munge.XXXXXX instead, named in
#                          DIR/munge.dir and removed by `down`
#   DIR/state/ DIR/spool/  slurmctld state, slurmd spool
#   DIR/log/               slurmctld.log slurmd.log jobcomp.log
#   DIR/run/               pid files
#
# Every request stays on 127.0.0.1 (NodeAddr, SlurmctldHost resolve there;
# the daemons themselves listen on all interfaces, as Slurm always does).
# Timeouts are short so that the failure tests run in seconds: cred_expire=10
# (a requeued job runs again about 11 s later), SlurmdTimeout=10 (a node whose
# slurmd died is DOWN after about 30 s), KillWait=5, MinJobAge=600 (scontrol
# and squeue -t all remember a finished job for 10 minutes: no slurmdbd).
# stdout carries only the export lines; messages go to stderr.
set -euo pipefail

die() {
    echo "local-cluster: $*" >&2
    exit 1
}
say() {
    echo "local-cluster: $*" >&2
}

verb=${1:-}
dir=${2:-}
[ -n "$verb" ] && [ -n "$dir" ] || die "usage: local-cluster.sh up|down|status|start-slurmd DIR"
case "$dir" in
/*) ;;
*) dir=$(pwd)/$dir ;;
esac
conf=$dir/etc/slurm.conf

# the folder of munge's key, socket, pid and log (see the layout above)
munge_dir() {
    if [ -s "$dir/munge.dir" ]; then cat "$dir/munge.dir"; else echo "$dir/munge"; fi
}
mdir=$(munge_dir)

install_packages() {
    local missing=() p
    for p in munge slurmctld slurmd slurm-client; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    say "installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    # The packages' post-install scripts try to start services; where no
    # init system runs they are refused, which is harmless here.
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null 2>&1 ||
        { apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; } ||
        die "cannot install ${missing[*]}"
}

# pid from a pid file, or empty
pid_of() {
    local f=$1
    [ -s "$f" ] && tr -dc '0-9' <"$f" || true
}

# true while pid runs (a zombie counts as stopped: it only waits to be reaped)
alive() {
    local st
    st=$(ps -o stat= -p "$1" 2>/dev/null | tr -d ' ') || return 1
    [ -n "$st" ] && [ "${st#Z}" = "$st" ]
}

# stop_pid NAME PIDFILE: TERM, wait up to 10 s, then KILL
stop_pid() {
    local name=$1 pid i
    pid=$(pid_of "$2")
    [ -n "$pid" ] || return 0
    if alive "$pid"; then
        kill -TERM "$pid" 2>/dev/null || true
        for i in $(seq 100); do
            alive "$pid" || break
            sleep 0.1
        done
        if alive "$pid"; then
            say "$name (pid $pid) ignored SIGTERM for 10 s: SIGKILL"
            kill -KILL "$pid" 2>/dev/null || true
            sleep 0.2
        fi
    fi
    # exited; its parent (init, since the daemons detach) reaps it, maybe a
    # moment later: wait for that so that no zombie is left behind
    local st
    for i in $(seq 100); do
        st=$(ps -o stat= -p "$pid" 2>/dev/null | tr -d ' ') || true
        [ -z "$st" ] && break
        sleep 0.1
    done
    [ -n "$st" ] && say "$name (pid $pid) exited but is still a zombie of pid $(ps -o ppid= -p "$pid" | tr -d ' ') after 10 s"
    rm -f "$2"
}

# true when nothing listens on TCP port $1 (read from /proc: ss may be missing)
port_free() {
    local hex
    hex=$(printf ':%04X ' "$1")
    ! cat /proc/net/tcp /proc/net/tcp6 2>/dev/null | awk '$4 == "0A" { print $2 " " }' | grep -q "$hex"
}

pick_ports() {
    ctl_port=6817
    d_port=6818
    while ! port_free "$ctl_port" || ! port_free "$d_port"; do
        if [ "$ctl_port" -eq 6817 ]; then ctl_port=16817; else ctl_port=$((ctl_port + 2)); fi
        d_port=$((ctl_port + 1))
        [ "$ctl_port" -lt 17817 ] || die "no free pair of ports for slurmctld and slurmd"
    done
}

write_conf() {
    local cpus
    cpus=$(nproc)
    cat >"$conf" <<EOF
# written by deploy/slurm/local-cluster.sh: one node, all state under $dir
ClusterName=dustdemtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctl_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$mdir/munge.socket,cred_expire=10
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1,sched_interval=2
ReturnToService=1
JobRequeue=1
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.log
MinJobAge=600
KillWait=5
SlurmdTimeout=10
MailProg=/bin/true
MpiDefault=none
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus Sockets=1 CoresPerSocket=$cpus ThreadsPerCore=1 RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
}

start_slurmd() {
    SLURM_CONF=$conf slurmd -N localhost -f "$conf" 2>>"$dir/log/slurmd.start" ||
        die "slurmd did not start (see $dir/log/slurmd.log)"
    wait_node_up
}

wait_node_up() {
    local i st=""
    for i in $(seq 150); do
        st=$(SLURM_CONF=$conf sinfo -h -o %T 2>/dev/null | head -n 1) || true
        case "$st" in
        idle | mixed | allocated) return 0 ;;
        esac
        sleep 0.2
    done
    die "the node did not become idle within 30 s (state '$st'; see $dir/log/)"
}

up() {
    [ "$(id -u)" -eq 0 ] || die "needs root (munge and slurmd run as root; packages may be installed)"
    if [ -f "$dir/run/slurmctld.pid" ] && alive "$(pid_of "$dir/run/slurmctld.pid")"; then
        die "a cluster already runs from $dir: local-cluster.sh down $dir first"
    fi
    [ ${#dir} -le 80 ] || die "$dir is too long: munge's socket path must stay under 108 bytes"
    install_packages
    remove_outside_munge_dir
    rm -rf "$dir"
    mkdir -p "$dir/etc" "$dir/state" "$dir/spool" "$dir/log" "$dir/run" "$dir/munge"
    mdir=$dir/munge
    if ! runuser -u munge -- test -x "$dir/munge" 2>/dev/null; then
        # munged runs as munge and must reach its files: not through a
        # parent it may not enter, so they go to a folder of their own
        mdir=$(mktemp -d /run/dustdem-munge.XXXXXX)
        echo "$mdir" >"$dir/munge.dir"
        say "the user munge cannot reach $dir: munge's files are in $mdir"
    fi
    chown munge: "$mdir"
    chmod 711 "$mdir"
    # a private key: 1024 random bytes, mode 400, owner munge
    head -c 1024 /dev/urandom >"$mdir/munge.key"
    chown munge: "$mdir/munge.key"
    chmod 400 "$mdir/munge.key"
    runuser -u munge -- munged --key-file="$mdir/munge.key" --socket="$mdir/munge.socket" \
        --pid-file="$mdir/munged.pid" --log-file="$mdir/munged.log" --seed-file="$mdir/munged.seed" ||
        die "munged did not start (see $mdir/munged.log)"
    pick_ports
    write_conf
    SLURM_CONF=$conf slurmctld -f "$conf" 2>>"$dir/log/slurmctld.start" ||
        die "slurmctld did not start (see $dir/log/slurmctld.log)"
    start_slurmd
    say "up: node localhost idle, $(nproc) CPUs, partition debug, ports $ctl_port/$d_port; stop with: local-cluster.sh down $dir"
    echo "export SLURM_CONF=$conf"
}

# the /run folder an earlier `up` of DIR gave munge's files, if any
remove_outside_munge_dir() {
    local m
    m=$(cat "$dir/munge.dir" 2>/dev/null || true)
    case "$m" in
    /run/dustdem-munge.*) rm -rf "$m" ;;
    esac
}

down() {
    [ -d "$dir" ] || die "$dir does not exist"
    local ctl i
    ctl=$(pid_of "$dir/run/slurmctld.pid")
    if [ -f "$conf" ] && [ -n "$ctl" ] && alive "$ctl"; then
        SLURM_CONF=$conf scancel --user=root 2>/dev/null || true
        for i in $(seq 100); do
            [ -z "$(SLURM_CONF=$conf squeue -h -o %i 2>/dev/null)" ] && break
            sleep 0.1
        done
    fi
    stop_pid slurmd "$dir/run/slurmd.pid"
    stop_pid slurmctld "$dir/run/slurmctld.pid"
    stop_pid munged "$mdir/munged.pid"
    remove_outside_munge_dir
    rm -f "$dir/munge.dir"
    say "down: stopped the cluster of $dir"
}

status() {
    local n f pid
    for n in slurmctld slurmd; do
        f=$dir/run/$n.pid
        pid=$(pid_of "$f")
        if [ -n "$pid" ] && alive "$pid"; then echo "$n $pid running"; else echo "$n stopped"; fi
    done
    pid=$(pid_of "$mdir/munged.pid")
    if [ -n "$pid" ] && alive "$pid"; then echo "munged $pid running"; else echo "munged stopped"; fi
    SLURM_CONF=$conf sinfo -h -o "node %n %T %E" 2>/dev/null || true
}

case "$verb" in
up) up ;;
down) down ;;
status) status ;;
start-slurmd) start_slurmd ;;
*) die "unknown verb '$verb' (up, down, status, start-slurmd)" ;;
esac
