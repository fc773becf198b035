# jobs.sh -- the job store: a retried submit with the same id creates one
# job (existing: true), also when the client retried against a stalled
# daemon (Lazy Pirate); the same id with another scene is refused; queueing
# of more jobs than workers (one worker: one running, the rest queued, run
# by priority then submission order); cancel of a queued and of a running
# job (and again: still cancelled); list with state and name filters and a
# limit; every finished job's result present.  The long job is held at
# step 200 (DUSTDEM_HOLD=long-1/step:200 in the daemon's environment) until
# it is cancelled, so it is running, and the others queued, however fast or
# slow the machine; waits are on conditions (300 s deadlines).
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/a.json" 4
tiny_scene "$TMP/long.json" 5 3e-5
DUSTDEM_HOLD=long-1/step:200 start_daemon s --workers 1

# idempotent submit
client submit "$TMP/a.json" --id same-1 --name first >/dev/null 2>&1 || fail "first submit failed"
client submit "$TMP/a.json" --id same-1 --name first >/dev/null 2>"$TMP/again.err" || fail "repeated submit failed"
grep -q "already known" "$TMP/again.err" || fail "a repeated submit did not report the existing job"
client submit "$TMP/long.json" --id same-1 >/dev/null 2>"$TMP/conflict.err"
rc=$?
[ $rc -eq 3 ] || fail "same id, other scene: exit $rc, not 3"
grep -q "conflict" "$TMP/conflict.err" || fail "no conflict message"
client list --json >"$TMP/l1.json" || fail "list failed"
[ "$(json "$TMP/l1.json" 'len([j for j in r["jobs"] if j["job"] == "same-1"])')" = 1 ] || fail "same-1 is not one job"
wait_for same-1 'j["state"] == "done"' 300

# Lazy Pirate against a stalled daemon: the first try times out (the daemon
# is stopped), the client reopens its socket and resends; once the daemon
# continues it sees the submit twice and still makes one job.  The many
# retries leave the daemon all the time it needs to answer once continued.
kill -STOP "$PID_s"
( sleep 1.5; kill -CONT "$PID_s" ) &
waker=$!
DD_TIMEOUT=0.6 DD_RETRIES=100 client submit "$TMP/a.json" --id retried >/dev/null 2>"$TMP/retried.err" ||
    fail "the retried submit failed: $(cat "$TMP/retried.err")"
wait "$waker"
client list --json >"$TMP/l2.json" || fail "list failed"
[ "$(json "$TMP/l2.json" 'len([j for j in r["jobs"] if j["job"] == "retried"])')" = 1 ] || fail "retried is not one job"
wait_for retried 'j["state"] == "done"' 300

# queueing: one worker, one long job running, others queued
client submit "$TMP/long.json" --id long-1 --name sweep-long >/dev/null 2>&1 || fail "submit long-1"
await_hold "$(job_dir long-1)" step:200
wait_for long-1 'j["state"] == "running" and j["step"] == 200' 300
client submit "$TMP/a.json" --id q-low --name sweep-low --priority -5 >/dev/null 2>&1 || fail "submit q-low"
client submit "$TMP/a.json" --id q-high --name sweep-high --priority 5 >/dev/null 2>&1 || fail "submit q-high"
client submit "$TMP/a.json" --id q-cancel --name other >/dev/null 2>&1 || fail "submit q-cancel"
client list --state queued --json >"$TMP/queued.json" || fail "list --state queued"
[ "$(json "$TMP/queued.json" 'sorted(j["job"] for j in r["jobs"])')" = "['q-cancel', 'q-high', 'q-low']" ] ||
    fail "queued jobs: $(json "$TMP/queued.json" '[j["job"] for j in r["jobs"]]')"
client list --state running --json >"$TMP/running.json" || fail "list --state running"
[ "$(json "$TMP/running.json" '[j["job"] for j in r["jobs"]]')" = "['long-1']" ] || fail "running is not long-1 alone"
client list --name sweep- --json >"$TMP/named.json" || fail "list --name"
[ "$(json "$TMP/named.json" 'len(r["jobs"])')" = 3 ] || fail "name filter"
client list --limit 2 --json >"$TMP/limited.json" || fail "list --limit"
[ "$(json "$TMP/limited.json" 'len(r["jobs"]) == 2 and r["more"] == 4')" = True ] || fail "limit/more"

# cancel a queued job, twice; then the running one
client cancel q-cancel >"$TMP/c1.out" || fail "cancel q-cancel"
grep -q "cancelled" "$TMP/c1.out" || fail "cancel did not say cancelled"
client cancel q-cancel >/dev/null || fail "a repeated cancel failed"
client cancel long-1 >/dev/null || fail "cancel long-1"
wait_for long-1 'j["state"] == "cancelled"' 300
client result long-1 >/dev/null 2>&1
rc=$?
[ $rc -eq 5 ] || fail "result of a cancelled job exited $rc, not 5"
client cancel same-1 >/dev/null 2>&1
rc=$?
[ $rc -eq 3 ] || fail "cancel of a done job exited $rc, not 3"

# the queue drains by priority: q-high starts before q-low
wait_for q-low 'j["state"] == "done"' 300
client status q-high --json >"$TMP/h.json"
client status q-low --json >"$TMP/lo.json"
hs=$(json "$TMP/h.json" 'r["jobs"][0]["started"]')
lo=$(json "$TMP/lo.json" 'r["jobs"][0]["started"]')
[ "$(python3 -c "print($hs < $lo)")" = True ] || fail "q-high did not start before q-low"
[ "$(json "$TMP/h.json" 'r["jobs"][0]["state"]')" = done ] || fail "q-high not done"
client status q-cancel --json >"$TMP/qc.json"
[ "$(json "$TMP/qc.json" 'r["jobs"][0]["started"] is None')" = True ] || fail "a cancelled queued job ran"
for j in same-1 retried q-high q-low; do
    [ -s "$TMP/s/jobs/$j/result.json" ] || fail "$j has no result.json"
done
client list --state done,cancelled --json >"$TMP/end.json" || fail "list done,cancelled"
[ "$(json "$TMP/end.json" 'len(r["jobs"])')" = 6 ] || fail "expected 6 ended jobs"
stop_daemon s
note ok
