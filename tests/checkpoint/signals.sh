# signals.sh -- SIGTERM, SIGINT and SIGUSR1 (what Slurm sends before the time
# limit) make the run write a checkpoint at once and exit 4; so does
# --max-wall-seconds.  Each resumes to the result of a run that never
# stopped.  (One process per directory: lock.sh.)  The signal comes while
# the run is held at step 700 (DUSTDEM_HOLD), so it stops exactly there on
# any machine; the wall-time budget is used up while the run is held at its
# start, so it stops at step 0.
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json" # 1462 steps
run_ref "$TMP/ref" "$TMP/s.json"

for sig in TERM INT USR1; do
    d="$TMP/sig-$sig"
    # periodic checkpoints off: the only ones are step 0 and the signal's
    DUSTDEM_HOLD=step:700 "$DUSTDEMD" run "$TMP/s.json" --out "$d" --checkpoint-every-seconds 0 > /dev/null \
        2> "$TMP/sig-$sig.stderr" &
    pid=$!
    await_hold "$d" step:700 "$pid"
    kill -"$sig" "$pid"
    rc=0
    wait "$pid" || rc=$?
    [ "$rc" -eq 4 ] || fail "SIG$sig: exit $rc, expected 4"
    grep -q "stopped at step 700 (SIG$sig); continue with: dustdemd run --resume" "$TMP/sig-$sig.stderr" ||
        fail "SIG$sig: no stop message at step 700"
    [ -f "$d/checkpoint-000000000700.h5" ] || fail "SIG$sig: no checkpoint of step 700"
    [ "$(count_ckpt "$d")" -eq 2 ] || fail "SIG$sig: $(count_ckpt "$d") checkpoints, expected those of steps 0 and 700"
    [ ! -e "$d/result.json" ] || fail "SIG$sig: a result was written"
    [ ! -e "$d/hold.step-700" ] || fail "SIG$sig: the hold file was left behind"
    expect_rc 0 "SIG$sig: resume" "$DUSTDEMD" run --resume "$d" --quiet
    same_result "$TMP/ref" "$d"
    note "SIG$sig: checkpointed at step 700, exit 4, resumed to the same result"
done

# --max-wall-seconds 0: the wall-time limit is already reached before the
# first step, on any machine (no time has to pass, nothing is timed)
d="$TMP/wall"
"$DUSTDEMD" run "$TMP/s.json" --out "$d" --max-wall-seconds 0 > /dev/null 2> "$TMP/wall.stderr" &
pid=$!
rc=0
wait "$pid" || rc=$?
[ "$rc" -eq 4 ] || fail "--max-wall-seconds: exit $rc, expected 4"
grep -q "stopped at step 0 (--max-wall-seconds)" "$TMP/wall.stderr" || fail "--max-wall-seconds: $(cat "$TMP/wall.stderr")"
expect_rc 0 "--max-wall-seconds: resume" "$DUSTDEMD" run --resume "$d" --quiet
same_result "$TMP/ref" "$d"

note ok
