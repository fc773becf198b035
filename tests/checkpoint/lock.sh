# lock.sh -- one writer per run directory.  While a run holds DIR, a second
# `dustdemd run` on DIR (--resume, or --resume-or-start as in a Slurm job
# requeued while its old copy still runs) is refused with exit 5, having
# written nothing, and names the holder (pid and host); with --wait-lock it
# waits, and once the holder stops (SIGTERM: checkpoint, exit 4) it resumes
# from the holder's checkpoint to the result of a run that never stopped.
# A stop signal ends the wait (exit 5), and the wait gives up after
# --wait-lock seconds.  Two copies started at once on an empty folder: one
# runs, the other waits and then finds the finished run -- one result, the
# reference one.
. "$(dirname "$0")/lib.sh"

# The holder is held at step 1000 (DUSTDEM_HOLD, in its environment only)
# for as long as the cases below need it, on any build; its SIGTERM then
# stops it there, and the waiting copy resumes from that very step.
write_scene "$TMP/s.json" # 1462 steps
run_ref "$TMP/ref" "$TMP/s.json"

# start_holder DIR: a run of s.json into DIR, held at step 1000 (its
# checkpoint of step 1000 written)
start_holder() {
    DUSTDEM_HOLD=step:1000 "$DUSTDEMD" run "$TMP/s.json" --out "$1" --resume-or-start --checkpoint-every-steps 500 \
        --quiet > /dev/null 2> "$TMP/holder.stderr" &
    holder=$!
    await_hold "$1" step:1000 "$holder"
    [ -f "$1/checkpoint-000000001000.h5" ] || fail "the held holder has no checkpoint of step 1000"
}

# waiting_copy STDERR: the copy writing STDERR waits for the lock
waiting_copy() {
    grep -q "waiting up to [0-9.]* s for it to end" "$1"
}

stop_holder() {
    kill -TERM "$holder"
    rc=0
    wait "$holder" || rc=$?
    [ "$rc" -eq 4 ] || fail "the holder: exit $rc after SIGTERM, expected 4"
}

# -- refused at once, nothing written
d="$TMP/a"
start_holder "$d"
ls -la "$d" > "$TMP/before.txt"
expect_rc 5 "second process, --resume" "$DUSTDEMD" run --resume "$d" --quiet
grep -q "in use by another dustdemd (pid $holder on $(hostname)" "$LAST_ERR" || fail "refusal: $(cat "$LAST_ERR")"
expect_rc 5 "second process, --resume-or-start" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --quiet
grep -q "nothing done (exit 5" "$LAST_ERR" || fail "refusal: $(cat "$LAST_ERR")"
[ "$(json_get "$d/progress.json" 'r["pid"]')" = "$holder" ] || fail "the refused process touched progress.json"

# -- a waiting copy gives up after --wait-lock seconds
t0=$(date +%s)
expect_rc 5 "--wait-lock 1" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --wait-lock 1 --quiet
[ $(($(date +%s) - t0)) -ge 1 ] || fail "--wait-lock 1 did not wait"
grep -q "waited --wait-lock seconds" "$LAST_ERR" || fail "--wait-lock 1: $(cat "$LAST_ERR")"

# -- a stop signal ends the wait
"$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --wait-lock 60 --quiet > /dev/null 2> "$TMP/w.stderr" &
waiter=$!
await "the copy with --wait-lock 60 waiting" waiting_copy "$TMP/w.stderr"
kill -TERM "$waiter"
rc=0
wait "$waiter" || rc=$?
[ "$rc" -eq 5 ] || fail "SIGTERM while waiting: exit $rc, expected 5"
grep -q "stopped while waiting" "$TMP/w.stderr" || fail "SIGTERM while waiting: $(cat "$TMP/w.stderr")"

# -- the waiting copy continues from the holder's checkpoint
"$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --wait-lock 60 --quiet > /dev/null 2> "$TMP/w.stderr" &
waiter=$!
await "the copy with --wait-lock 60 waiting" waiting_copy "$TMP/w.stderr"
stop_holder
step=$(sed -n 's/.*stopped at step \([0-9]*\) (SIGTERM).*/\1/p' "$TMP/holder.stderr")
[ "$step" = 1000 ] || fail "the holder did not say it stopped at its hold, step 1000: $(cat "$TMP/holder.stderr")"
rc=0
wait "$waiter" || rc=$?
[ "$rc" -eq 0 ] || fail "the waiting copy: exit $rc"
grep -q "resuming $d from checkpoint-$(printf %012d "$step").h5" "$TMP/w.stderr" ||
    fail "the waiting copy did not resume from the holder's step $step: $(cat "$TMP/w.stderr")"
same_result "$TMP/ref" "$d"
note "waited for the holder, resumed from its step $step, same result"

# -- two copies at once on an empty folder
d="$TMP/b"
mkdir "$d"
for k in 1 2; do
    "$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --wait-lock 120 --quiet > /dev/null \
        2> "$TMP/race$k.stderr" &
    eval "race$k=\$!"
done
for k in 1 2; do
    eval "p=\$race$k"
    rc=0
    wait "$p" || rc=$?
    [ "$rc" -eq 0 ] || fail "racing copy $k: exit $rc"
done
same_result "$TMP/ref" "$d"
[ "$(grep -l 'resuming' "$TMP/race1.stderr" "$TMP/race2.stderr" | wc -l)" -eq 1 ] ||
    fail "exactly one racing copy should have resumed the other's run"
[ "$(json_get "$d/progress.json" 'r["state"]')" = done ] || fail "progress.json does not say done"
note ok
