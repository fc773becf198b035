# hostile.sh -- bad input never hurts the daemon: daemon_hostile (hostile.c)
# sends thousands of malformed, truncated, oversized, multi-frame and random
# messages to a daemon holding a finished job; each is answered (with an
# error where it is not a valid request), the daemon stays up, the job and
# the job count are unchanged, and the daemon still stops cleanly.  A
# result.json damaged on disk is reported as an error reply.
. "$(dirname "$0")/lib.sh"
HOSTILE=${EXTRA:?usage: sh hostile.sh DUSTDEMD DUSTDEM SOURCE_DIR DAEMON_HOSTILE}

tiny_scene "$TMP/tiny.json" 4
start_daemon s
id=$(client submit "$TMP/tiny.json" 2>/dev/null | head -n 1)
wait_for "$id" 'j["state"] == "done"' 60
"$HOSTILE" "$DUSTDEM_ENDPOINT" "$id" >"$TMP/hostile.out" 2>"$TMP/hostile.log"
rc=$?
cat "$TMP/hostile.out" >&2
[ $rc -eq 0 ] || fail "daemon_hostile failed ($rc)"
client ping >/dev/null || fail "the daemon does not answer after the flood"
client result "$id" --json >"$TMP/result.json" || fail "the result is gone"
cmp -s "$TMP/result.json" "$TMP/s/jobs/$id/result.json" || fail "the result changed"
# a result.json damaged on disk gives an error reply (internal), not a malformed one
head -c 100 "$TMP/result.json" >"$TMP/s/jobs/$id/result.json"
client result "$id" --json >/dev/null 2>"$TMP/damaged.err"
rc=$?
[ $rc -eq 3 ] || fail "a damaged result.json gave exit $rc, not 3"
grep -q "damaged" "$TMP/damaged.err" || fail "no 'damaged' in: $(cat "$TMP/damaged.err")"
client ping >/dev/null || fail "the daemon does not answer after the damaged result"
stop_daemon s
grep -q "stopped cleanly" "$TMP/s.log" || fail "no clean stop"
note ok
