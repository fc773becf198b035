# crash_write.sh -- the process is killed (SIGKILL, via the test-only hook
# DUSTDEM_FAULT=kill-after:STAGE@N) at each stage inside the checkpoint
# writer: after creating the temporary file, half-way through it, before
# fsync, before the rename, and after the rename before the directory fsync.
# The resume always succeeds from the last complete checkpoint (never the
# temporary file) and ends bitwise equal to an uninterrupted run.  Killed in
# the very first write, no checkpoint exists: --resume refuses, and
# --resume-or-start starts over, still ending equal.
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json"
run_ref "$TMP/ref" "$TMP/s.json"

# checkpoints at 0, 300, 600, ...: the third write is the one of step 600
for stage in create mid-write before-fsync before-rename before-dir-fsync; do
    d="$TMP/k-$stage"
    rc=0
    DUSTDEM_FAULT="kill-after:$stage@3" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --checkpoint-every-steps 300 \
        --quiet > /dev/null 2> "$TMP/k-$stage.stderr" || rc=$?
    [ "$rc" -eq 137 ] || fail "$stage: exit $rc, expected 137 (SIGKILL)"
    if [ "$stage" = before-dir-fsync ]; then
        want=600
        [ ! -e "$d/.checkpoint.h5.tmp" ] || fail "$stage: the temporary file was not renamed"
    else
        want=300
        [ -e "$d/.checkpoint.h5.tmp" ] || fail "$stage: no temporary file (not killed inside the writer?)"
        [ ! -e "$d/checkpoint-000000000600.h5" ] || fail "$stage: step 600 appeared before its rename"
    fi
    [ -f "$d/checkpoint-000000000300.h5" ] || fail "$stage: the checkpoint of step 300 is gone"
    [ ! -e "$d/result.json" ] || fail "$stage: result.json after a crash"
    expect_rc 0 "$stage: resume" "$DUSTDEMD" run --resume "$d" --quiet
    grep -q "resuming .* from checkpoint-$(printf %012d $want).h5" "$LAST_ERR" ||
        fail "$stage: resumed from the wrong checkpoint: $(grep resuming "$LAST_ERR")"
    [ ! -e "$d/.checkpoint.h5.tmp" ] || fail "$stage: a temporary file is left after the resumed run"
    same_result "$TMP/ref" "$d"
    same_state "$(final_ckpt "$TMP/ref")" "$(final_ckpt "$d")"
done

# killed inside the first write (step 0): nothing to resume
d="$TMP/first"
rc=0
DUSTDEM_FAULT="kill-after:mid-write@1" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --quiet > /dev/null \
    2> "$TMP/first.stderr" || rc=$?
[ "$rc" -eq 137 ] || fail "first write: exit $rc, expected 137"
expect_rc 2 "resume without a checkpoint" "$DUSTDEMD" run --resume "$d" --quiet
grep -q "holds no checkpoint" "$LAST_ERR" || fail "no clear message: $(cat "$LAST_ERR")"
expect_rc 0 "resume-or-start without a checkpoint" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --quiet
same_result "$TMP/ref" "$d"

# an invalid fault specification is refused, not ignored
expect_rc 2 "bad DUSTDEM_FAULT" env DUSTDEM_FAULT=kill-after:nowhere "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/bad" --quiet
grep -q "unknown stage" "$LAST_ERR" || fail "bad DUSTDEM_FAULT: $(cat "$LAST_ERR")"
note ok
