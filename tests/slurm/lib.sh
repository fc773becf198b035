# lib.sh -- helpers for the Slurm tests (sourced, POSIX sh), on top of
# tests/daemon/lib.sh (start_daemon, client, json, wait_for, same_result,
# tiny_scene, fail, note, $TMP).
#
# Every script is called as `sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR CLUSTER_DIR`
# with the cluster of deploy/slurm/local-cluster.sh running from CLUSTER_DIR
# (the ctest fixture slurm_cluster starts it); without one (not root) the
# script exits 77: skipped.  After sourcing:
#   $CLUSTER, SLURM_CONF         the cluster
#   start_slurm_daemon NAME [ARGS]  dustdemd serve --executor slurm (poll 0.5 s)
#   sid ID                       the Slurm job id recorded for job ID of daemon s
#   sq_state SID                 Slurm's state of SID (squeue -t all), or ""
#   restarts SID                 Slurm's restart count of SID (scontrol)
#   wait_until WHAT SECONDS CMD...  polls CMD (0.2 s) until it succeeds
#   progress ID EXPR             python3 expression on job ID's progress.json `r`
#   t_now / since T              wall clock in s (3 decimals) / seconds since T
#   measured TEXT                a line for the report ("measured: ...")
#   slurm_jobs_of ID             Slurm jobs (any state) whose comment names job ID
#   ref_run SCENE DIR            `dustdemd run` of SCENE on this machine
# On exit every Slurm job of the user is cancelled and the daemons killed.
. "$(dirname "$0")/../daemon/lib.sh"
CLUSTER=$EXTRA
if [ -z "$CLUSTER" ] || [ ! -f "$CLUSTER/etc/slurm.conf" ]; then
    echo "$SCRIPT_NAME: no Slurm cluster at '$CLUSTER' (deploy/slurm/local-cluster.sh up needs root): skipped" >&2
    exit 77
fi
SLURM_CONF=$CLUSTER/etc/slurm.conf
export SLURM_CONF
sinfo -h > /dev/null 2>&1 || fail "the cluster at $CLUSTER does not answer (sinfo)"

slurm_cleanup() {
    for p in $DAEMON_PIDS; do kill -9 "$p" 2> /dev/null; done
    scancel --user="$(id -u)" 2> /dev/null
    i=0
    while [ -n "$(squeue -h -u "$(id -u)" -o %i 2> /dev/null)" ] && [ $i -lt 150 ]; do
        sleep 0.2
        i=$((i + 1))
    done
    # a node a test left down comes back for the next test
    scontrol update NodeName=localhost State=RESUME > /dev/null 2>&1
    cleanup
}
trap slurm_cleanup EXIT

start_slurm_daemon() {
    n=$1
    shift
    start_daemon "$n" --executor slurm --slurm-poll 0.5 --checkpoint-every 2 "$@"
}

sid() {
    json "$TMP/${2:-s}/jobs/$1/slurm.json" 'r["slurm_job_id"]'
}

sq_state() {
    squeue -h -t all -j "$1" -o %T 2> /dev/null | head -n 1
}

restarts() {
    scontrol -o show job "$1" 2> /dev/null | tr ' ' '\n' | sed -n 's/^Restarts=//p'
}

wait_until() {
    what=$1
    limit=$2
    shift 2
    t0=$(date +%s)
    until "$@"; do
        [ $(($(date +%s) - t0)) -lt "$limit" ] || fail "$what: not within $limit s"
        sleep 0.2
    done
}

progress() {
    f="$TMP/${3:-s}/jobs/$1/progress.json"
    [ -f "$f" ] && json "$f" "$2" 2> /dev/null
}

t_now() {
    date +%s.%N | cut -c1-14
}

since() {
    python3 -c "import sys, time; print('%.1f' % (time.time() - float(sys.argv[1])))" "$1"
}

measured() {
    echo "measured: $SCRIPT_NAME: $*" >&2
}

slurm_jobs_of() {
    squeue -h -t all -u "$(id -u)" -o '%A %k' | grep -c ":$1\$"
}

ref_run() {
    "$DUSTDEMD" run "$1" --out "$2" --quiet > /dev/null 2>&1 || fail "dustdemd run $1 failed"
}

# long_scene FILE MAX_TIME: two R/r1 = 7 aggregates (274 particles) at
# 20 m/s run to MAX_TIME without stopping early (1e-6 s = 73,095 steps,
# 15-40 s on the test machine)
long_scene() {
    cat > "$1" << J
{ "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 7, "filling_factor": 0.4 } },
  "stop": { "max_time": $2, "when_decided": false } }
J
}
