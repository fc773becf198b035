# disk_full.sh -- a checkpoint that cannot be written (ENOSPC injected by
# DUSTDEM_FAULT=enospc-at:STAGE@N, and a real write failure: a file-size
# limit, EFBIG) is reported, leaves no temporary file, keeps the earlier
# checkpoints, and the run goes on to the same result (the default) -- or,
# with --stop-on-checkpoint-error (or checkpoint.stop_on_error in the
# scene), stops with exit 1 and resumes from the previous checkpoint to the
# same result.
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json"
run_ref "$TMP/ref" "$TMP/s.json"

# default: report and go on (the third write is step 600)
for stage in mid-write before-fsync; do
    d="$TMP/go-$stage"
    expect_rc 0 "$stage: keep running" env DUSTDEM_FAULT="enospc-at:$stage@3" "$DUSTDEMD" run "$TMP/s.json" \
        --out "$d" --checkpoint-every-steps 300 --keep 5 --quiet
    grep -q "checkpoint at step 600 not written: .*No space left on device (injected by DUSTDEM_FAULT); the earlier checkpoints are kept" "$LAST_ERR" ||
        fail "$stage: the failure is not reported: $(cat "$LAST_ERR")"
    [ ! -e "$d/.checkpoint.h5.tmp" ] || fail "$stage: the temporary file was left behind"
    [ ! -e "$d/checkpoint-000000000600.h5" ] || fail "$stage: a checkpoint of step 600 exists"
    for s in 0 300 900 1200 1462; do
        [ -f "$d/checkpoint-$(printf %012d $s).h5" ] || fail "$stage: checkpoint of step $s missing"
    done
    same_result "$TMP/ref" "$d"
done

# stop cleanly: exit 1, the checkpoint of step 300 intact, resume to the same end
d="$TMP/stop"
expect_rc 1 "stop on error" env DUSTDEM_FAULT="enospc-at:mid-write@3" "$DUSTDEMD" run "$TMP/s.json" --out "$d" \
    --checkpoint-every-steps 300 --stop-on-checkpoint-error --quiet
grep -q "stopping (--stop-on-checkpoint-error)" "$LAST_ERR" || fail "stop on error: $(cat "$LAST_ERR")"
[ ! -e "$d/result.json" ] || fail "stop on error: a result was written"
[ ! -e "$d/.checkpoint.h5.tmp" ] || fail "stop on error: the temporary file was left behind"
expect_rc 0 "inspect the kept checkpoint" "$DUSTDEMD" inspect "$d/checkpoint-000000000300.h5"
expect_rc 0 "resume after the stop" "$DUSTDEMD" run --resume "$d" --quiet
same_result "$TMP/ref" "$d"

# the same, asked for by the scene
sed 's/"stop": {/"checkpoint": { "every_steps": 300, "stop_on_error": true },\n  "stop": {/' "$TMP/s.json" > "$TMP/s2.json"
expect_rc 1 "stop on error (scene)" env DUSTDEM_FAULT="enospc-at:before-fsync@2" "$DUSTDEMD" run "$TMP/s2.json" \
    --out "$TMP/stop2" --quiet
[ -f "$TMP/stop2/checkpoint-000000000000.h5" ] || fail "stop on error (scene): step 0 lost"
expect_rc 0 "resume (scene)" "$DUSTDEMD" run --resume "$TMP/stop2" --quiet
same_result "$TMP/ref" "$TMP/stop2"

# a real write failure: files may not exceed 64 blocks, far below a checkpoint
# (the result, a few kB, still fits); SIGXFSZ ignored so write() fails (EFBIG)
d="$TMP/limit"
rc=0
(trap '' XFSZ; ulimit -f 64 && exec "$DUSTDEMD" run "$TMP/s.json" --out "$d" --checkpoint-every-steps 500 --quiet) \
    > /dev/null 2> "$TMP/limit.stderr" || rc=$?
[ "$rc" -eq 0 ] || fail "file-size limit: exit $rc"
grep -q "checkpoint at step 0 not written: cannot write .*File too large" "$TMP/limit.stderr" ||
    fail "file-size limit: not reported: $(cat "$TMP/limit.stderr")"
[ "$(count_ckpt "$d")" -eq 0 ] || fail "file-size limit: a checkpoint was written"
[ ! -e "$d/.checkpoint.h5.tmp" ] || fail "file-size limit: the temporary file was left behind"
same_result "$TMP/ref" "$d"
note ok
