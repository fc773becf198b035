# random_kill.sh -- SIGKILL at random moments of a run that checkpoints
# often (so that many kills land inside a checkpoint write): after each kill
# the run is resumed (--resume-or-start), and after the last one it runs to
# the end.  The result and the final state are bitwise those of a run that
# was never killed.  The random delays are printed with their seed, so a
# failure can be replayed (CKPT_KILL_SEED=...).
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json" 1.5e-7
run_ref "$TMP/ref" "$TMP/s.json"

seed=${CKPT_KILL_SEED:-$(od -An -N2 -tu2 /dev/urandom | tr -d ' ')}
note "seed $seed"
delays=$(awk -v s="$seed" 'BEGIN { srand(s); for (i = 0; i < 5; i++) printf "%.3f ", 0.05 + rand() * 0.9 }')
d="$TMP/k"
round=0
for delay in $delays; do
    round=$((round + 1))
    "$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --checkpoint-every-steps 200 --quiet \
        > /dev/null 2> "$TMP/round$round.stderr" &
    pid=$!
    sleep "$delay"
    kill -KILL "$pid" 2> /dev/null
    rc=0
    wait "$pid" || rc=$?
    [ "$rc" -eq 137 ] || [ "$rc" -eq 0 ] || fail "round $round: exit $rc"
    note "round $round: killed after ${delay}s (exit $rc), newest $(basename "$(final_ckpt "$d")" 2> /dev/null)"
    # keep (2), plus one when killed between a rename and the pruning
    [ "$(count_ckpt "$d")" -le 3 ] || fail "round $round: $(count_ckpt "$d") checkpoints, keep is 2"
done
expect_rc 0 "final resume" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --quiet
same_result "$TMP/ref" "$d"
[ "$(count_ckpt "$d")" -eq 2 ] || fail "$(count_ckpt "$d") checkpoints at the end, keep is 2"
same_state "$(final_ckpt "$TMP/ref")" "$(final_ckpt "$d")"
note ok
