# restart.sh -- jobs survive the daemon.  A collision runs with a checkpoint
# every 0.3 s of wall time; the daemon is killed with SIGKILL while it runs,
# restarted on the same state directory, and the job resumes from its
# newest valid checkpoint (resumed_step > 0) and ends with the same
# result.json, bit for bit, as an uninterrupted `dustdemd run`.  Then the
# same with SIGTERM: the daemon checkpoints the running job and exits 0
# within its stop timeout; after a restart the job completes identically.
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/scene.json" 5 1e-5 # several seconds: still running when killed
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/ref" --quiet >/dev/null 2>&1 || fail "dustdemd run failed"

for how in KILL TERM; do
    start_daemon s --checkpoint-every 0.3
    id=$(client submit "$TMP/scene.json" --id "job-$how" 2>/dev/null | head -n 1)
    [ "$id" = "job-$how" ] || fail "submit gave '$id'"
    wait_for "$id" 'j["checkpoint_step"] is not None and j["checkpoint_step"] > 0' 60
    client status "$id" --json >"$TMP/before.json"
    [ "$(json "$TMP/before.json" 'r["jobs"][0]["state"]')" = running ] || fail "$how: the job is not running"
    t0=$(date +%s)
    kill -"$how" "$PID_s"
    wait "$PID_s"
    rc=$?
    elapsed=$(($(date +%s) - t0))
    if [ "$how" = TERM ]; then
        [ $rc -eq 0 ] || fail "SIGTERM: exit status $rc"
        [ $elapsed -le 10 ] || fail "SIGTERM: took $elapsed s to stop"
        grep -q "interrupted by a daemon shutdown" "$TMP/s/jobs/$id/status.json" ||
            fail "SIGTERM: status.json does not record the interruption"
    fi
    start_daemon s --checkpoint-every 0.3
    wait_for "$id" 'j["state"] in ("done", "failed", "cancelled")' 120
    client status "$id" --json >"$TMP/after.json"
    [ "$(json "$TMP/after.json" 'r["jobs"][0]["state"]')" = done ] || fail "$how: the job did not finish"
    [ "$(json "$TMP/after.json" 'r["jobs"][0]["resumed_step"] is not None and r["jobs"][0]["resumed_step"] > 0')" = True ] ||
        fail "$how: the job did not resume from a checkpoint"
    client result "$id" --json >"$TMP/result-$how.json" || fail "$how: result failed"
    same_result "$TMP/result-$how.json" "$TMP/ref/result.json"
    note "$how: resumed from step $(json "$TMP/after.json" 'r["jobs"][0]["resumed_step"]'), same result"
    stop_daemon s
done
note ok
