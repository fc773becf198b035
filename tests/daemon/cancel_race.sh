# cancel_race.sh -- a cancel that reaches a job after its run has finished
# (issue 17, defect 6): the run is held at its end (DUSTDEM_HOLD=race/end:
# result.json written, the worker not yet ended), the cancel is answered
# while it is held (the cancel ends the hold, as a stop signal ends the
# runner's, and the run still ends done): the done end with its result wins.
# The job is done, its result is served (the bytes of result.json), its
# message says the cancel came too late, a second cancel is a conflict, and
# all of it holds after a restart (status.json says done).
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/a.json" 4
export DUSTDEM_HOLD=race/end
start_daemon s --workers 1
jd="$TMP/s/jobs/race"

client submit "$TMP/a.json" --id race >/dev/null 2>"$TMP/submit.err" || fail "submit: $(cat "$TMP/submit.err")"
t0=$(date +%s)
while [ ! -f "$jd/hold.end" ]; do
    [ $(($(date +%s) - t0)) -lt 120 ] || fail "the run did not reach its end hold within 120 s"
    sleep 0.05
done
[ -s "$jd/result.json" ] || fail "held at end without result.json"
client status race --json >"$TMP/held.json" || fail "status while held"
[ "$(json "$TMP/held.json" 'r["jobs"][0]["state"]')" = running ] ||
    fail "held at end, the job is $(json "$TMP/held.json" 'r["jobs"][0]["state"]'), not running"

# the cancel arrives while the finished run has not yet said done
client cancel race >"$TMP/cancel.out" 2>"$TMP/cancel.err" || fail "cancel: $(cat "$TMP/cancel.err")"
rm -f "$jd/hold.end" # released (the cancel may have ended the hold already)
wait_for race 'j["state"] != "running"' 120
client status race --json >"$TMP/end.json" || fail "status after the end"
[ "$(json "$TMP/end.json" 'r["jobs"][0]["state"]')" = done ] ||
    fail "the finished job ended $(json "$TMP/end.json" 'r["jobs"][0]["state"]') after a late cancel, not done"
json "$TMP/end.json" 'r["jobs"][0]["message"]' | grep -q "cancel too late" ||
    fail "the message does not say the cancel came too late: $(json "$TMP/end.json" 'r["jobs"][0]["message"]')"
grep -q "job=race done: .*the cancel came too late" "$TMP/s.log" || fail "the log does not say the cancel came too late"

client result race --json >"$TMP/result.json" 2>"$TMP/result.err" || fail "result refused: $(cat "$TMP/result.err")"
same_result "$TMP/result.json" "$jd/result.json"
rc=0
client cancel race >/dev/null 2>&1 || rc=$?
[ $rc -eq 3 ] || fail "a cancel of the done job exited $rc, not 3 (conflict)"

# on disk as well: a restart finds it done, with its result
stop_daemon s
[ "$(json "$jd/status.json" 'r["jobs"][0]["state"]')" = done ] || fail "status.json does not say done"
unset DUSTDEM_HOLD
start_daemon s --workers 1
client result race --json >"$TMP/result2.json" 2>"$TMP/result2.err" || fail "result after a restart: $(cat "$TMP/result2.err")"
same_result "$TMP/result2.json" "$jd/result.json"
stop_daemon s
note ok
