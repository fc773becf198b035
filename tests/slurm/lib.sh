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
#   wait_run ID EXPR SECONDS     polls job ID's progress.json until EXPR (on r) holds
#   run_gone ID                  the process that wrote that progress.json has exited
#   exited PID                   the process has ended (gone or a zombie)
#   pj ID KEY                    a plain value of job ID's progress.json (sed: fast)
#   running ID [RESTARTS [STEP]] the run of ID runs (that restart, past STEP, with a
#                                checkpoint after step 0)
#   freeze PID                   SIGSTOP, killed at clean-up
#   measured TEXT                a line for the report ("measured: ...")
#   log_gap A B [LOG]            seconds between two lines of the daemon log (its
#                                timestamps): the last matching A, the next matching B
#   slurm_jobs_of ID             Slurm jobs (any state) of job ID of daemon s (by the
#                                comment token, which names the daemon's instance)
#   ref_run SCENE DIR            DIR/result.json of `dustdemd run` of SCENE on this
#                                machine (computed once per scene and cluster)
#   long_job [ARGS]              $TMP/long.json, its reference into $TMP/ref in the
#                                background (long_ref_wait), daemon s with ARGS;
#                                LONG_TIME: its max_time (default 5e-6 s);
#                                LONG_EVERY: a checkpoint every LONG_EVERY steps
#                                (the scene's checkpoint.every_steps); LONG_HOLD:
#                                the daemon's DUSTDEM_HOLD, which its Slurm jobs
#                                inherit (sbatch's default --export=ALL)
#   long_scene FILE [MAX_TIME [EVERY_STEPS]]  the long scene (below)
#   long_scene_for SECONDS FILE  the long scene (SECONDS is ignored: nothing is
#                                timed any more; hold the run instead)
#   submit_running ID [SCENE]    submit, wait until it runs with a checkpoint; SID
#   submit_held ID POINT [SCENE] submit, wait until its run holds at POINT (the
#                                daemon's DUSTDEM_HOLD names ID/POINT); SID
#   jdir ID                      job ID's folder under daemon s
# A run the test must catch still running (slurmd killed, node DOWN, time
# limit, cancel) is held at a named step (DUSTDEM_HOLD, tests/holdlib.sh)
# until the event has happened, then released: no scene is sized to this
# machine's speed.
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

# on failure, also what Slurm and the runs say
fail() {
    echo "FAIL $SCRIPT_NAME: $*" >&2
    echo "--- squeue -t all; sinfo" >&2
    squeue -t all -u "$(id -u)" -o '%A %T %r %k' >&2 2> /dev/null
    sinfo -h -o '%n %T %E' >&2 2> /dev/null
    for f in "$TMP"/*/jobs/*/slurm.out "$TMP"/*/jobs/*/progress.json "$TMP"/*/jobs/*/slurm.json "$TMP"/*.log; do
        [ -f "$f" ] && { echo "--- $f (last 30 lines)" >&2; tail -n 30 "$f" >&2; }
    done
    exit 1
}

FROZEN_PIDS=""
# freeze PID: SIGSTOP, remembered so that the clean-up never leaves it behind
freeze() {
    kill -STOP "$1" && FROZEN_PIDS="$FROZEN_PIDS $1"
}

slurm_cleanup() {
    for p in $DAEMON_PIDS $FROZEN_PIDS; do kill -9 "$p" 2> /dev/null; done
    # a slurmd a test killed comes back for the next test
    sd=$(cat "$CLUSTER/run/slurmd.pid" 2> /dev/null)
    if [ -z "$sd" ] || ! kill -0 "$sd" 2> /dev/null; then
        bash "$SRC/deploy/slurm/local-cluster.sh" start-slurmd "$CLUSTER" > /dev/null 2>&1
    fi
    scancel --user="$(id -u)" 2> /dev/null
    i=0
    while [ -n "$(squeue -h -u "$(id -u)" -o %i 2> /dev/null)" ] && [ $i -lt 150 ]; do
        sleep 0.2
        i=$((i + 1))
    done
    # a node or partition a test left down comes back for the next test
    scontrol update NodeName=localhost State=RESUME > /dev/null 2>&1
    scontrol update PartitionName=debug State=UP > /dev/null 2>&1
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

# sq_gone_or SID STATE: Slurm job SID has left squeue or is in STATE
sq_gone_or() {
    _st=$(sq_state "$1")
    [ -z "$_st" ] || [ "$_st" = "$2" ]
}

restarts() {
    scontrol -o show job "$1" 2> /dev/null | tr ' ' '\n' | sed -n 's/^Restarts=//p'
}

wait_until() {
    what=$1
    limit=$2
    shift 2
    _w0=$(date +%s)
    until "$@"; do
        [ $(($(date +%s) - _w0)) -lt "$limit" ] || fail "$what: not within $limit s"
        sleep 0.1
    done
}

progress() {
    f="$TMP/${3:-s}/jobs/$1/progress.json"
    [ -f "$f" ] && json "$f" "$2" 2> /dev/null
}

t_now() {
    date +%s.%N | cut -c1-14
}

# run_gone ID: the run that wrote job ID's progress.json has exited
run_gone() {
    p=$(progress "$1" 'r["pid"]')
    [ -n "$p" ] && ! kill -0 "$p" 2> /dev/null
}

# pj ID KEY [DAEMON]: a plain value (number, word, null) of job ID's
# progress.json, read with sed: cheap enough to poll a loaded machine fast
pj() {
    _f="$TMP/${3:-s}/jobs/$1/progress.json"
    [ -f "$_f" ] && sed -n "s/^[[:space:]]*\"$2\":[[:space:]]*\"\{0,1\}\([^\",]*\)\"\{0,1\},\{0,1\}[[:space:]]*\$/\1/p" "$_f"
}

# running ID [RESTARTS [MIN_STEP]]: the run of job ID is running (in that
# Slurm restart, past that step, with a checkpoint after step 0)
running() {
    [ "$(pj "$1" state)" = running ] || return 1
    [ -z "${2:-}" ] || [ "$(pj "$1" slurm_restarts)" = "$2" ] || return 1
    [ "$(pj "$1" step)" -gt "${3:-0}" ] 2> /dev/null && [ "$(pj "$1" checkpoint_step)" -gt 0 ] 2> /dev/null
}

# exited PID: the process has ended (gone, or a zombie not yet reaped)
exited() {
    _st=$(ps -o stat= -p "$1" 2> /dev/null | tr -d ' ')
    [ -z "$_st" ] || [ "${_st#Z}" != "$_st" ]
}

# wait_run ID EXPR SECONDS: polls job ID's progress.json until EXPR (on r) holds
wait_run() {
    wait_until "job $1: $2" "$3" sh -c \
        "[ -f '$TMP/s/jobs/$1/progress.json' ] && python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); sys.exit(0 if ($2) else 1)' '$TMP/s/jobs/$1/progress.json'"
}

since() {
    python3 -c "import sys, time; print('%.1f' % (time.time() - float(sys.argv[1])))" "$1"
}

# log_gap A B [LOG]: seconds from the last daemon log line matching A to the
# first later one matching B (grep -E patterns; the log's own timestamps)
log_gap() {
    python3 - "$1" "$2" "${3:-$TMP/s.log}" << 'PY'
import re, sys, datetime
a, b, path = sys.argv[1:4]
def t(line):
    m = re.match(r"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d+)Z", line)
    return datetime.datetime.fromisoformat(m.group(1)).timestamp() if m else None
lines = [l for l in open(path, errors="replace") if t(l) is not None]
ia = max((i for i, l in enumerate(lines) if re.search(a, l)), default=None)
ib = next((i for i in range(ia + 1 if ia is not None else 0, len(lines)) if re.search(b, lines[i])), None)
print("%.2f" % (t(lines[ib]) - t(lines[ia])) if ia is not None and ib is not None else "?")
PY
}

measured() {
    echo "measured: $SCRIPT_NAME: $*" >&2
}

slurm_jobs_of() {
    squeue -h -t all -u "$(id -u)" -o '%A %k' | grep -c " dustdem:$(cat "$TMP/${2:-s}/slurm/instance"):$1\$"
}

ref_run() {
    # one reference per scene text and ctest run: kept beside the cluster,
    # which `local-cluster.sh up` wipes (and this build's dustdemd is fixed)
    key=$(sha256sum "$1" | cut -c1-16)
    if [ ! -f "$CLUSTER/refs/$key/result.json" ]; then
        mkdir -p "$CLUSTER/refs"
        rm -rf "$CLUSTER/refs/$key.tmp.$$"
        "$DUSTDEMD" run "$1" --out "$CLUSTER/refs/$key.tmp.$$" --quiet > /dev/null 2>&1 || fail "dustdemd run $1 failed"
        mv "$CLUSTER/refs/$key.tmp.$$" "$CLUSTER/refs/$key" 2> /dev/null || rm -rf "$CLUSTER/refs/$key.tmp.$$"
    fi
    mkdir -p "$2"
    cp "$CLUSTER/refs/$key/result.json" "$2/result.json"
}

# long_job: the long scene in $TMP/long.json, its reference computed in the
# background into $TMP/ref (long_ref_wait waits for it), daemon s started
# (with DUSTDEM_HOLD=$LONG_HOLD when that is set)
long_job() {
    long_scene "$TMP/long.json" "${LONG_TIME:-5e-6}" "${LONG_EVERY:-}"
    ref_run "$TMP/long.json" "$TMP/ref" &
    LONG_REF=$!
    if [ -n "${LONG_HOLD:-}" ]; then
        DUSTDEM_HOLD=$LONG_HOLD start_slurm_daemon s "$@"
    else
        start_slurm_daemon s "$@"
    fi
}

long_ref_wait() {
    wait "$LONG_REF" && [ -f "$TMP/ref/result.json" ] || fail "the reference run"
}

# submit_running ID [SCENE]: submits SCENE (default the long one) as job ID
# and waits until its run runs with a checkpoint; SID is its Slurm job id
submit_running() {
    client submit "${2:-$TMP/long.json}" --id "$1" > /dev/null 2>&1 || fail "submit $1"
    wait_until "$1 running with a checkpoint" 300 running "$1"
    SID=$(sid "$1")
}

jdir() {
    echo "$TMP/s/jobs/$1"
}

# submit_held ID POINT [SCENE]: submits SCENE (default the long one) as job
# ID and waits until its run holds at POINT (step:N, start, end: the daemon
# was started with DUSTDEM_HOLD naming ID/POINT); SID is its Slurm job id
submit_held() {
    client submit "${3:-$TMP/long.json}" --id "$1" > /dev/null 2>&1 || fail "submit $1"
    await_hold "$(jdir "$1")" "$2"
    SID=$(sid "$1")
}

# long_scene FILE [MAX_TIME [EVERY_STEPS]]: two R/r1 = 7 aggregates (274
# particles) at 20 m/s run to MAX_TIME (default 5e-6 s: 365,000 steps)
# without stopping early; EVERY_STEPS: a checkpoint every that many steps
# (checkpoint.every_steps: the steps of the checkpoints are known)
long_scene() {
    if [ -n "${3:-}" ]; then
        _every=", \"checkpoint\": { \"every_steps\": $3 }"
    else
        _every=""
    fi
    cat > "$1" << J
{ "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 7, "filling_factor": 0.4 } },
  "stop": { "max_time": ${2:-5e-6}, "when_decided": false }$_every }
J
}

# long_scene_for SECONDS FILE: once the long scene made as long as about
# SECONDS of a timed run here; now the plain long scene (a test that needs
# the run still running holds it: DUSTDEM_HOLD)
long_scene_for() {
    long_scene "$2"
}
