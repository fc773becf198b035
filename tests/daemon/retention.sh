# retention.sh -- --retain-finished-count and --retain-finished-seconds
# (also from the --config file): finished jobs beyond the limit leave the
# job table and `list`, their folders move to STATE/archive/<id>/ with the
# scene, status and result (no checkpoints, no snapshots); a campaign's jobs
# stay, a finished one of an unfinished campaign too; a submit/cancel loop
# keeps the table bounded (load.jobs of ping); a restart agrees.
# One worker, held by a job that runs far longer than the test (cancelled
# when the test wants the worker), so that which jobs are queued, cancelled
# and done, and in what order they finish, never depends on speed.
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/long.json" 5 1
tiny_scene "$TMP/p.json" 4
cat >"$TMP/c.json" <<'J'
{ "name": "keep",
  "scene": { "setup": { "kind": "collision", "aggregate": { "radius_over_r1": 4, "filling_factor": 0.4 } } },
  "vary": { "setup.relative_velocity": [40, 100], "runs": 1 } }
J
printf 'workers = 1\nretain-finished-count = 3\n' >"$TMP/dd.conf"

ids() {
    client list --limit 10000 --json >"$TMP/ids.json" || fail "list"
    json "$TMP/ids.json" '" ".join(sorted(j["job"] for j in r["jobs"]))'
}
jobs_known() {
    client ping --json >"$TMP/ping.json" || fail "ping"
    json "$TMP/ping.json" 'r["load"]["jobs"]'
}
archived() {
    ls "$TMP/r/archive" 2>/dev/null | wc -l
}
wait_until() { # SHELL-CONDITION SECONDS WHAT
    t0=$(date +%s)
    while ! eval "$1"; do
        [ $(($(date +%s) - t0)) -lt "$2" ] || fail "$3 (not within $2 s)"
        sleep 0.1
    done
}

start_daemon r --config "$TMP/dd.conf"
client submit "$TMP/long.json" --id long --priority 100 >/dev/null || fail "submit long"
wait_for long 'j["state"] == "running"' 120
client campaign submit "$TMP/c.json" >/dev/null || fail "campaign submit"
client cancel keep-p0-r1 >/dev/null || fail "cancel a run of the campaign"
for i in 1 2 3 4 5 6 7 8; do
    client submit "$TMP/p.json" --id "p$i" >/dev/null || fail "submit p$i"
done
for i in 1 2 3 4 5 6; do
    client cancel "p$i" >/dev/null || fail "cancel p$i"
done
# six cancelled, three kept: p1 p2 p3 purged (the longest finished)
wait_until '[ "$(archived)" -ge 3 ]' 60 "p1..p3 not archived"
# exactly three: the pass purged no more (the loop below shows later passes purge no more either)
[ "$(archived)" = 3 ] || fail "archive: $(ls "$TMP/r/archive")"
[ "$(ids)" = "keep-p0-r1 keep-p1-r1 long p4 p5 p6 p7 p8" ] || fail "after the purge: $(ids)"
for i in 1 2 3; do
    for f in scene.json status.json job.log; do
        [ -f "$TMP/r/archive/p$i/$f" ] || fail "archive/p$i lacks $f"
    done
    [ "$(json "$TMP/r/archive/p$i/status.json" 'r["jobs"][0]["state"]')" = cancelled ] || fail "archive/p$i: state"
    [ ! -e "$TMP/r/jobs/p$i" ] || fail "jobs/p$i is still there"
    rc=0
    client status "p$i" >/dev/null 2>&1 || rc=$?
    [ $rc -eq 3 ] || fail "status of purged p$i: exit $rc"
done
[ "$(json "$TMP/ids.json" '[j["state"] for j in r["jobs"] if j["job"] == "keep-p0-r1"][0]')" = cancelled ] ||
    fail "keep-p0-r1 (cancelled, its campaign unfinished) is not listed cancelled"

# submit and cancel in a loop: the table stays bounded
before=$(jobs_known)
[ "$before" = 8 ] || fail "ping: $before jobs known, expected 8"
i=1
while [ $i -le 30 ]; do
    client submit "$TMP/p.json" --id "q$i" >/dev/null || fail "submit q$i"
    client cancel "q$i" >/dev/null || fail "cancel q$i"
    i=$((i + 1))
done
wait_until '[ "$(archived)" -ge 33 ]' 60 "q1..q30 not archived"
[ "$(jobs_known)" = 8 ] || fail "after 30 submits and cancels: $(jobs_known) jobs known, expected 8"
[ "$(ids)" = "keep-p0-r1 keep-p1-r1 long p7 p8 q28 q29 q30" ] || fail "after the loop: $(ids)"

# the worker free: the campaign's other run, p7 and p8 run to done
client cancel long >/dev/null || fail "cancel long"
wait_for p8 'j["state"] == "done"' 120
wait_for p7 'j["state"] == "done"' 120
wait_for keep-p1-r1 'j["state"] == "done"' 120
client submit "$TMP/p.json" --id p9 >/dev/null || fail "submit p9"
wait_for p9 'j["state"] == "done"' 120
# finished, oldest first: q28 q29 q30 long p7 p8 p9 (the campaign's run before p7: submitted first)
wait_until '[ "$(ids)" = "keep-p0-r1 keep-p1-r1 p7 p8 p9" ]' 60 "after p9: $(ids)"
client submit "$TMP/p.json" --id p10 >/dev/null || fail "submit p10"
wait_for p10 'j["state"] == "done"' 120
wait_until '[ "$(ids)" = "keep-p0-r1 keep-p1-r1 p10 p8 p9" ]' 60 "after p10: $(ids)"
[ -f "$TMP/r/archive/p7/result.json" ] || fail "archive/p7 has no result"
same_result "$TMP/r/archive/p7/result.json" "$TMP/r/jobs/p8/result.json" # the same scene
ls -R "$TMP/r/archive" | grep -q -E 'checkpoint-|snapshot' && fail "the archive keeps checkpoints or snapshots"
before=$(ids)
stop_daemon r

# a restart agrees
start_daemon r --config "$TMP/dd.conf"
[ "$(ids)" = "$before" ] || fail "after restart: $(ids), before: $before"
[ "$(archived)" = 38 ] || fail "after restart: $(archived) archived"
stop_daemon r

# by age, and the command line over the config file
start_daemon r --config "$TMP/dd.conf" --retain-finished-count 0 --retain-finished-seconds 0.5
wait_until '[ "$(ids)" = "keep-p0-r1 keep-p1-r1" ]' 60 "by age: $(ids)"
[ "$(archived)" = 41 ] || fail "by age: $(archived) archived"
# p8 again (its id is free): purged, its archive gets a free name
client submit "$TMP/p.json" --id p8 >/dev/null || fail "submit p8 again"
wait_until '[ -e "$TMP/r/archive/p8.1" ]' 120 "the second p8 not archived as p8.1"
[ "$(ids)" = "keep-p0-r1 keep-p1-r1" ] || fail "after p8 again: $(ids)"
stop_daemon r

# bad values are refused at start
rc=0
"$DUSTDEMD" serve --state "$TMP/bad" --bind "ipc://$TMP/bad.sock" --retain-finished-count -1 2>"$TMP/bad.err" || rc=$?
[ $rc -eq 2 ] && grep -q "retain-finished-count" "$TMP/bad.err" || fail "a negative count: exit $rc $(cat "$TMP/bad.err")"
note "ok"
