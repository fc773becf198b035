# signals.sh -- SIGTERM, SIGINT and SIGUSR1 (what Slurm sends before the time
# limit) make the run write a checkpoint at once and exit 4; so does
# --max-wall-seconds.  Each resumes to the result of a run that never
# stopped.  (One process per directory: lock.sh.)
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json" 6e-7
run_ref "$TMP/ref" "$TMP/s.json"

for sig in TERM INT USR1; do
    d="$TMP/sig-$sig"
    # periodic checkpoints off: the only ones are step 0 and the signal's
    "$DUSTDEMD" run "$TMP/s.json" --out "$d" --checkpoint-every-seconds 0 > /dev/null 2> "$TMP/sig-$sig.stderr" &
    pid=$!
    sleep 0.4
    kill -"$sig" "$pid"
    rc=0
    wait "$pid" || rc=$?
    [ "$rc" -eq 4 ] || fail "SIG$sig: exit $rc, expected 4"
    grep -q "stopped at step [0-9]* (SIG$sig); continue with: dustdemd run --resume" "$TMP/sig-$sig.stderr" ||
        fail "SIG$sig: no stop message"
    step=$(sed -n "s/.*stopped at step \([0-9]*\) (SIG$sig).*/\1/p" "$TMP/sig-$sig.stderr")
    [ -f "$d/checkpoint-$(printf %012d "$step").h5" ] || fail "SIG$sig: no checkpoint of step $step"
    [ ! -e "$d/result.json" ] || fail "SIG$sig: a result was written"
    expect_rc 0 "SIG$sig: resume" "$DUSTDEMD" run --resume "$d" --quiet
    same_result "$TMP/ref" "$d"
    note "SIG$sig: checkpointed at step $step, exit 4, resumed to the same result"
done

d="$TMP/wall"
expect_rc 4 "--max-wall-seconds" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --max-wall-seconds 0.3
grep -q "stopped at step [0-9]* (--max-wall-seconds)" "$LAST_ERR" || fail "--max-wall-seconds: $(cat "$LAST_ERR")"
expect_rc 0 "--max-wall-seconds: resume" "$DUSTDEMD" run --resume "$d" --quiet
same_result "$TMP/ref" "$d"

note ok
