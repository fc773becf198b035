# restart.sh -- jobs survive the daemon.  A collision runs with a checkpoint
# every 10,000 steps (the scene's checkpoint.every_steps) and is held at step
# 20,000 (DUSTDEM_HOLD=job-KILL/step:20000, its checkpoint written first);
# the daemon is killed with SIGKILL there, restarted on the same state
# directory (without the hold), and the job resumes from that checkpoint
# (resumed_step 20000) and ends with the same result.json, bit for bit, as
# an uninterrupted `dustdemd run`.  Then the same with SIGTERM: the daemon
# checkpoints the held job (step 20000) and exits 0 within its stop timeout;
# after a restart the job completes identically.
. "$(dirname "$0")/lib.sh"

cat >"$TMP/scene.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5, "seed": 3,
             "aggregate": { "radius_over_r1": 5, "filling_factor": 0.4 } },
  "stop": { "when_decided": false, "max_time": 1e-6 }, "checkpoint": { "every_steps": 10000 } }
J
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/ref" --quiet >/dev/null 2>&1 || fail "dustdemd run failed"

for how in KILL TERM; do
    DUSTDEM_HOLD=job-$how/step:20000 start_daemon s --checkpoint-every 0.3
    id=$(client submit "$TMP/scene.json" --id "job-$how" 2>/dev/null | head -n 1)
    [ "$id" = "job-$how" ] || fail "submit gave '$id'"
    await_hold "$(job_dir "$id")" step:20000
    client status "$id" --json >"$TMP/before.json"
    [ "$(json "$TMP/before.json" '(lambda j: (j["state"], j["step"], j["checkpoint_step"]))(r["jobs"][0])')" = \
        "('running', 20000, 20000)" ] || fail "$how: held at step 20000: $(cat "$TMP/before.json")"
    t0=$(date +%s)
    kill -"$how" "$PID_s"
    wait "$PID_s"
    rc=$?
    elapsed=$(($(date +%s) - t0))
    if [ "$how" = TERM ]; then
        [ $rc -eq 0 ] || fail "SIGTERM: exit status $rc"
        [ $elapsed -le 10 ] || fail "SIGTERM: took $elapsed s to stop"
        grep -q "interrupted by a daemon shutdown at step 20000 (checkpointed)" "$TMP/s/jobs/$id/status.json" ||
            fail "SIGTERM: status.json does not record the interruption"
    fi
    start_daemon s --checkpoint-every 0.3
    wait_for "$id" 'j["state"] in ("done", "failed", "cancelled")' 300
    client status "$id" --json >"$TMP/after.json"
    [ "$(json "$TMP/after.json" 'r["jobs"][0]["state"]')" = done ] || fail "$how: the job did not finish"
    [ "$(json "$TMP/after.json" 'r["jobs"][0]["resumed_step"]')" = 20000 ] ||
        fail "$how: the job did not resume from its checkpoint of step 20000: $(cat "$TMP/after.json")"
    client result "$id" --json >"$TMP/result-$how.json" || fail "$how: result failed"
    same_result "$TMP/result-$how.json" "$TMP/ref/result.json"
    note "$how: resumed from step $(json "$TMP/after.json" 'r["jobs"][0]["resumed_step"]'), same result"
    stop_daemon s
done
note ok
