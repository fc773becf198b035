# lock.sh -- one daemon per state directory: a second one on the same
# directory refuses to start (exit 1, naming the holder) and leaves the
# first serving.  A client of a daemon that is not there gives a clear
# message and exit 1 within its timeout, never a hang.  A configuration
# file is read, and the command line wins over it; deploy/dustdemd.conf.example
# is valid; a bad option is refused (exit 2).
. "$(dirname "$0")/lib.sh"

start_daemon s
"$DUSTDEMD" serve --state "$TMP/s" --bind "ipc://$TMP/other.sock" >"$TMP/second.log" 2>&1
rc=$?
[ $rc -eq 1 ] || fail "a second daemon on the same state exited $rc, not 1"
grep -q "in use by another dustdemd" "$TMP/second.log" || fail "the refusal does not say why: $(cat "$TMP/second.log")"
client ping >/dev/null || fail "the first daemon stopped answering"
stop_daemon s

t0=$(date +%s)
"$DUSTDEM" --endpoint "ipc://$TMP/nobody.sock" --timeout 0.3 --retries 1 ping >/dev/null 2>"$TMP/unreach.err"
rc=$?
[ $rc -eq 1 ] || fail "an unreachable daemon gave exit $rc, not 1"
[ $(($(date +%s) - t0)) -le 5 ] || fail "the unreachable ping took too long"
grep -q "no reply from ipc://$TMP/nobody.sock after 2 tries" "$TMP/unreach.err" ||
    fail "unclear message: $(cat "$TMP/unreach.err")"

cat >"$TMP/d.conf" <<C
# example configuration
workers = 3
max-queued = 7   # comment after a value
bind = ipc://$TMP/conf.sock
C
start_daemon c --config "$TMP/d.conf" --workers 2 --bind "ipc://$TMP/conf.sock"
client ping --json >"$TMP/ping.json" || fail "ping failed"
[ "$(json "$TMP/ping.json" 'r["load"]["workers"], r["load"]["max_queued"]')" = "(2, 7)" ] ||
    fail "config not applied: $(cat "$TMP/ping.json")"
stop_daemon c
# the shipped example configuration is valid (its bind is overridden here)
start_daemon e --config "$SRC/deploy/dustdemd.conf.example" --bind "ipc://$TMP/e.sock"
client ping --json >"$TMP/e.json" || fail "ping of the example-configured daemon failed"
[ "$(json "$TMP/e.json" 'r["load"]["max_particles"]')" = 400000 ] || fail "the example configuration was not read"
stop_daemon e
"$DUSTDEMD" serve --state "$TMP/x" --workers 0 >/dev/null 2>"$TMP/bad.err"
rc=$?
[ $rc -eq 2 ] || fail "--workers 0 exited $rc, not 2"
grep -q "workers must be an integer in \[1, 256\]" "$TMP/bad.err" || fail "bad option message: $(cat "$TMP/bad.err")"
# never more simulation threads than CPUs: workers x threads per job
cpus=$(nproc)
"$DUSTDEMD" serve --state "$TMP/x" --workers 1 --threads-per-job $((cpus + 1)) >/dev/null 2>"$TMP/cpus.err"
rc=$?
[ $rc -eq 2 ] || fail "more threads than CPUs exited $rc, not 2"
grep -q "more than the $cpus CPUs" "$TMP/cpus.err" || fail "thread budget message: $(cat "$TMP/cpus.err")"
note ok
