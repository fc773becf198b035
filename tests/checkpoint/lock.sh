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

# The holder must outlive the cases below (about 3 s of commands) on any
# build: a fast Release build runs 1e-6 s of this scene in about 1.5 s, a
# sanitizer build ten times slower.  So the reference run of 1e-6 s is timed
# and the scene made long enough for about 8 s (1e-6 to 6e-6 s).
write_scene "$TMP/s.json" 1e-6
t0=$(date +%s.%N)
run_ref "$TMP/ref" "$TMP/s.json"
t1=$(date +%s.%N)
len=$(awk -v a="$t0" -v b="$t1" 'BEGIN { k = int(8 / (b - a + 1e-3)) + 1; if (k > 6) k = 6; print k }')
if [ "$len" -gt 1 ]; then
    write_scene "$TMP/s.json" "${len}e-6"
    rm -rf "$TMP/ref"
    run_ref "$TMP/ref" "$TMP/s.json"
fi
note "scene of ${len}e-6 s"

# start_holder DIR: a run of s.json into DIR, once it has written a checkpoint
start_holder() {
    "$DUSTDEMD" run "$TMP/s.json" --out "$1" --resume-or-start --checkpoint-every-steps 500 --quiet \
        > /dev/null 2> "$TMP/holder.stderr" &
    holder=$!
    i=0
    # any checkpoint: the rotation may already have removed the one of step 0
    while ! ls "$1"/checkpoint-*.h5 > /dev/null 2>&1 && [ $i -lt 200 ]; do
        sleep 0.05
        i=$((i + 1))
    done
    ls "$1"/checkpoint-*.h5 > /dev/null 2>&1 || fail "the holder wrote no checkpoint within 10 s"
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
sleep 0.5
kill -TERM "$waiter"
rc=0
wait "$waiter" || rc=$?
[ "$rc" -eq 5 ] || fail "SIGTERM while waiting: exit $rc, expected 5"
grep -q "stopped while waiting" "$TMP/w.stderr" || fail "SIGTERM while waiting: $(cat "$TMP/w.stderr")"

# -- the waiting copy continues from the holder's checkpoint
"$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --wait-lock 60 --quiet > /dev/null 2> "$TMP/w.stderr" &
waiter=$!
sleep 0.5
kill -0 "$waiter" 2> /dev/null || fail "the waiting copy did not wait: $(cat "$TMP/w.stderr")"
stop_holder
step=$(sed -n 's/.*stopped at step \([0-9]*\) (SIGTERM).*/\1/p' "$TMP/holder.stderr")
[ -n "$step" ] || fail "the holder did not say where it stopped: $(cat "$TMP/holder.stderr")"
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
