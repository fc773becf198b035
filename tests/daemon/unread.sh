# unread.sh -- a client that never reads its replies (issue 17, defect 10):
# 1,000 jobs (a campaign; one runs, held at its start, the rest queued), then
# daemon_unread (unread.c) sends 800 status requests for every job (about
# 0.4 MB each) without reading one, and a cancel of the queued job `marker`
# after them; another client's requests are all answered meanwhile, and the
# daemon's VmRSS grows by no more than 150 of those replies (it keeps at most
# 64 per peer and drops the rest; without the bound it held all 800, some
# 320 MB).  The daemon then still answers, logs the drops, and stops cleanly.
. "$(dirname "$0")/lib.sh"
UNREAD=${EXTRA:?usage: sh unread.sh DUSTDEMD DUSTDEM SOURCE_DIR DAEMON_UNREAD}

cat >"$TMP/many.json" <<'J'
{ "name": "many",
  "scene": { "setup": { "kind": "collision", "aggregate": { "radius_over_r1": 4, "filling_factor": 0.4 } } },
  "vary": { "setup.relative_velocity": [5, 6], "runs": 500 } }
J
tiny_scene "$TMP/a.json" 4
# Under AddressSanitizer freed blocks wait in its quarantine (256 MB), which
# VmRSS would count as the daemon's: none for this daemon (other builds ignore it)
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=0"
export DUSTDEM_HOLD=start
start_daemon s --workers 1 --max-queued 2000
unset DUSTDEM_HOLD
DD_TIMEOUT=120 DD_RETRIES=0 client campaign submit "$TMP/many.json" >/dev/null 2>"$TMP/sub.err" ||
    fail "campaign submit: $(cat "$TMP/sub.err")"
DD_TIMEOUT=300 DD_RETRIES=0 client submit "$TMP/a.json" --id marker >/dev/null 2>"$TMP/marker.err" || fail "submit marker: $(cat "$TMP/marker.err")"
# every job of the campaign is in the table at once; its folders follow: wait for the last
t0=$(date +%s)
while [ "$(ls "$TMP/s/jobs" | wc -l)" -lt 1001 ]; do
    [ $(($(date +%s) - t0)) -lt 300 ] || fail "the 1,001 job folders were not written within 300 s"
    sleep 0.2
done
client status marker --json >"$TMP/m.json" || fail "status marker"
[ "$(json "$TMP/m.json" 'r["jobs"][0]["state"]')" = queued ] || fail "marker is not queued"

"$UNREAD" "$DUSTDEM_ENDPOINT" "$PID_s" marker 800 >"$TMP/unread.out" 2>"$TMP/unread.err" ||
    fail "daemon_unread: $(cat "$TMP/unread.err") $(cat "$TMP/unread.out")"
cat "$TMP/unread.out" >&2
kill -0 "$PID_s" 2>/dev/null || fail "the daemon died"
client ping >/dev/null || fail "no ping after the unread client"
grep -q "reply was dropped: its client has 64 replies unread" "$TMP/s.log" || fail "the daemon did not log the drops"
stop_daemon s
note ok
