# threads.sh -- a continuation across a thread-count change is bitwise
# equal: a system large enough to run in parallel (two R/r1 = 18 aggregates,
# 4 666 particles, above the engine's one-thread threshold of 4 096) is
# checkpointed at step 600 on 2 threads while contacts form and break,
# resumed on 1 thread, and compared with an uninterrupted 1-thread run.
. "$(dirname "$0")/lib.sh"

cat > "$TMP/s.json" <<'J'
{ "effects": { "damping": { "model": "viscous", "ratio": 0.05 } },
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 18, "filling_factor": 0.4 } },
  "time_step": 0.05, "stop": { "max_time": 1.1e-8, "when_decided": false } }
J
expect_rc 0 "reference (1 thread)" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/ref" --threads 1 --quiet
expect_rc 4 "2 threads, stop at 600" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/b" --threads 2 --stop-at-step 600 --quiet
"$DUSTDEMD" inspect "$TMP/b/checkpoint-000000000600.h5" > "$TMP/i.out" 2>&1 || fail "inspect"
grep -q 'created [1-9][0-9]*, deleted [1-9]' "$TMP/i.out" || fail "no contact event by step 600: $(grep contacts "$TMP/i.out")"
grep -q '2 threads' "$TMP/i.out" || fail "the checkpoint was not written by a 2-thread run"
expect_rc 0 "resume on 1 thread" "$DUSTDEMD" run --resume "$TMP/b" --threads 1 --quiet
same_result "$TMP/ref" "$TMP/b"
same_state "$(final_ckpt "$TMP/ref")" "$(final_ckpt "$TMP/b")"
note ok
