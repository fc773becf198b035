# lib.sh -- helpers for the daemon tests (sourced, POSIX sh).
#
# Every script is called as `sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR [EXTRA]`.
# After sourcing:
#   $DUSTDEMD $DUSTDEM $SRC    the programs under test and the source tree
#   $TMP                       a fresh directory, removed on exit (daemons
#                              started here are killed on exit as well)
#   fail MSG / note MSG        report and exit 1 / progress to stderr
#   start_daemon NAME [ARGS]   dustdemd serve with state $TMP/NAME and an
#                              ipc:// socket in $TMP (unless ARGS bind); waits
#                              until it answers ping; sets $PID_<NAME>, and
#                              DUSTDEM_ENDPOINT to its endpoint
#   stop_daemon NAME           SIGTERM, wait, check exit status 0
#   client ARGS                dustdem with short timeouts (DD_TIMEOUT, DD_RETRIES)
#   json FILE EXPR             python3 expression on the parsed object `r`
#   wait_for ID EXPR SECONDS   polls `dustdem status ID --json` until the
#                              python3 expression on its job `j` holds
#   same_result A B            two result.json files equal, bit for bit,
#                              except wall_seconds
#   tiny_scene FILE R [LONG]   a collision of two CPE aggregates of radius R
#                              r1; LONG: run to max_time LONG s (no early stop)
#   job_dir ID [DAEMON]        the folder of job ID of daemon DAEMON (s)
# and from tests/holdlib.sh: await, await_hold, held, release, hold_file,
# hold_step, $HOLD_DEADLINE.  A job is held at a named point by starting the
# daemon with DUSTDEM_HOLD=ID/POINT in its environment (its workers, and the
# Slurm jobs it submits, inherit it): `DUSTDEM_HOLD=long-1/step:400
# start_daemon s`, then `await_hold "$(job_dir long-1)" step:400`.
set -u
DUSTDEMD=${1:?usage: sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR}
DUSTDEM=${2:?usage: sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR}
SRC=${3:?usage: sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR}
EXTRA=${4:-}
TMP=$(mktemp -d) || exit 1
SCRIPT_NAME=$(basename "$0" .sh)
DAEMON_PIDS=""
export OMP_WAIT_POLICY=passive
unset DUSTDEM_HOLD # only where a test sets it
. "$(dirname "$0")/../holdlib.sh"
cleanup() {
    for p in $DAEMON_PIDS; do kill -9 "$p" 2>/dev/null; done
    rm -rf "$TMP"
}
trap cleanup EXIT

fail() {
    echo "FAIL $SCRIPT_NAME: $*" >&2
    for f in "$TMP"/*.log; do
        [ -f "$f" ] && { echo "--- $f (last 30 lines)" >&2; tail -n 30 "$f" >&2; }
    done
    exit 1
}

note() {
    [ -n "${DD_TRACE:-}" ] && date +%T.%N >&2
    echo "$SCRIPT_NAME: $*" >&2
}

client() {
    "$DUSTDEM" --timeout "${DD_TIMEOUT:-2}" --retries "${DD_RETRIES:-2}" "$@"
}

start_daemon() {
    name=$1
    shift
    case " $* " in
        *" --bind "*) bind_args="" ;;
        *) bind_args="--bind ipc://$TMP/$name.sock" ;;
    esac
    # shellcheck disable=SC2086
    "$DUSTDEMD" serve --state "$TMP/$name" $bind_args "$@" >>"$TMP/$name.log" 2>&1 &
    pid=$!
    eval "PID_$name=$pid"
    DAEMON_PIDS="$DAEMON_PIDS $pid"
    i=0
    while [ $i -lt 200 ]; do
        if [ -f "$TMP/$name/endpoint" ]; then
            DUSTDEM_ENDPOINT=$(cat "$TMP/$name/endpoint")
            export DUSTDEM_ENDPOINT
            if DD_TIMEOUT=0.5 DD_RETRIES=0 client ping >/dev/null 2>&1; then
                return 0
            fi
        fi
        kill -0 "$pid" 2>/dev/null || fail "daemon $name exited at start"
        sleep 0.05
        i=$((i + 1))
    done
    fail "daemon $name did not answer within 10 s"
}

stop_daemon() {
    eval "pid=\$PID_$1"
    kill -TERM "$pid"
    wait "$pid"
    rc=$?
    [ $rc -eq 0 ] || fail "daemon $1 exited with $rc after SIGTERM"
}

json() {
    python3 -c 'import json, sys
r = json.load(open(sys.argv[1]))
print(eval(sys.argv[2]))' "$1" "$2"
}

wait_for() {
    id=$1
    expr=$2
    limit=$3
    t0=$(date +%s)
    while :; do
        if client status "$id" --json >"$TMP/wait.json" 2>/dev/null &&
            [ "$(json "$TMP/wait.json" "(lambda j: bool($expr))(r['jobs'][0])")" = True ]; then
            return 0
        fi
        [ $(($(date +%s) - t0)) -lt "$limit" ] || fail "job $id: '$expr' not reached within $limit s"
        sleep 0.1
    done
}

same_result() {
    grep -v '"wall_seconds"' "$1" >"$TMP/a.cmp"
    grep -v '"wall_seconds"' "$2" >"$TMP/b.cmp"
    cmp -s "$TMP/a.cmp" "$TMP/b.cmp" || {
        diff "$TMP/a.cmp" "$TMP/b.cmp" | head -20 >&2
        fail "$1 and $2 differ"
    }
}

tiny_scene() {
    if [ -n "${3:-}" ]; then
        stop=", \"stop\": { \"when_decided\": false, \"max_time\": $3 }"
    else
        stop=""
    fi
    cat >"$1" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5, "seed": 3,
             "aggregate": { "radius_over_r1": $2, "filling_factor": 0.4 } }$stop }
J
}

job_dir() {
    echo "$TMP/${2:-s}/jobs/$1"
}
