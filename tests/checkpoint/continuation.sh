# continuation.sh -- a run checkpointed and stopped while contacts are being
# created and broken, then resumed in a new process, ends bitwise equal to a
# run that never stopped: result.json (but for wall_seconds) and the full
# final state (inspect --dump of the final checkpoints) are byte-equal.
# Also with the cadence changed on resume, twice interrupted, with
# viscoelastic damping and sub-step contact creation, and a resume of a
# finished run (rewrites the same result).
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json"
run_ref "$TMP/ref" "$TMP/s.json"

# stop at step 400: the aggregates touched at ~180, contacts now form and break
expect_rc 4 "stop at 400" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/b" --checkpoint-every-steps 200 \
    --stop-at-step 400 --quiet
ck="$TMP/b/checkpoint-000000000400.h5"
[ -f "$ck" ] || fail "no checkpoint at step 400"
"$DUSTDEMD" inspect "$ck" > "$TMP/i.out" 2> "$TMP/i.stderr" || fail "inspect $ck"
grep -q 'created [1-9][0-9]*, deleted [1-9]' "$TMP/i.out" || fail "no contact created and broken by step 400: $(grep contacts "$TMP/i.out")"
grep -q 'checks        passed' "$TMP/i.out" || fail "inspect does not say the checks passed"
expect_rc 0 "resume b" "$DUSTDEMD" run --resume "$TMP/b" --quiet
grep -q "resuming .* from checkpoint-000000000400.h5" "$LAST_ERR" || fail "resume did not start from step 400"
same_result "$TMP/ref" "$TMP/b"
same_state "$(final_ckpt "$TMP/ref")" "$(final_ckpt "$TMP/b")"

# twice interrupted, the cadence changed at each resume
expect_rc 4 "c: stop at 333" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/c" --stop-at-step 333 --quiet
expect_rc 4 "c: stop at 901" "$DUSTDEMD" run --resume "$TMP/c" --checkpoint-every-steps 77 --stop-at-step 901 --quiet
expect_rc 0 "c: resume" "$DUSTDEMD" run --resume "$TMP/c" --quiet
same_result "$TMP/ref" "$TMP/c"
same_state "$(final_ckpt "$TMP/ref")" "$(final_ckpt "$TMP/c")"

# resuming a finished run writes the same result again
cp "$TMP/c/result.json" "$TMP/c-result.json"
expect_rc 0 "resume of a finished run" "$DUSTDEMD" run --resume "$TMP/c" --quiet
same_result "$TMP/ref" "$TMP/c"

# viscoelastic damping and sub-step contact creation
write_scene "$TMP/v.json" 2e-8 '{ "model": "viscoelastic", "t_vis": 1e-12 }' substep
run_ref "$TMP/vref" "$TMP/v.json"
expect_rc 4 "v: stop at 500" "$DUSTDEMD" run "$TMP/v.json" --out "$TMP/v" --stop-at-step 500 --quiet
expect_rc 0 "v: resume" "$DUSTDEMD" run --resume "$TMP/v" --quiet
same_result "$TMP/vref" "$TMP/v"
same_state "$(final_ckpt "$TMP/vref")" "$(final_ckpt "$TMP/v")"
note ok
