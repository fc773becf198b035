# rotation.sh -- the newest K checkpoints are kept (K = --keep, the scene's
# checkpoint.keep, default 2) and never a temporary file; the scene's
# checkpoint cadence is used; a new run into a directory of an unfinished
# run is refused (nothing changed), one of a finished run moves its
# checkpoints to DIR/previous/ (nothing deleted); --resume-or-start starts,
# resumes, and refuses a directory of another scene; a finished run is
# whose checkpoints --keep-finished removed is recognised as done, also
# when its aggregate is read from a file (whose crossing radius only the
# particle set resolves: before, such a run started again from step 0).
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json"
run_ref "$TMP/ref" "$TMP/s.json"
[ "$(count_ckpt "$TMP/ref")" -eq 2 ] || fail "default keep is not 2"

expect_rc 0 "keep 3" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/k3" --checkpoint-every-steps 100 --keep 3 --quiet
[ "$(count_ckpt "$TMP/k3")" -eq 3 ] || fail "keep 3: $(ls "$TMP/k3")"
[ -f "$TMP/k3/checkpoint-000000001462.h5" ] && [ -f "$TMP/k3/checkpoint-000000001400.h5" ] &&
    [ -f "$TMP/k3/checkpoint-000000001300.h5" ] || fail "keep 3: not the newest three: $(ls "$TMP/k3")"
[ ! -e "$TMP/k3/.checkpoint.h5.tmp" ] || fail "keep 3: a temporary file is left"
same_result "$TMP/ref" "$TMP/k3"

expect_rc 0 "keep 1" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/k1" --checkpoint-every-steps 100 --keep 1 --quiet
[ "$(count_ckpt "$TMP/k1")" -eq 1 ] && [ -f "$TMP/k1/checkpoint-000000001462.h5" ] || fail "keep 1: $(ls "$TMP/k1")"

# the scene's run options
sed 's/"stop": {/"checkpoint": { "every_steps": 250, "keep": 4 },\n  "stop": {/' "$TMP/s.json" > "$TMP/s250.json"
expect_rc 0 "scene cadence" "$DUSTDEMD" run "$TMP/s250.json" --out "$TMP/sc"
grep -q "checkpoints every 250 steps, every 900 s, keep 4" "$LAST_ERR" || fail "scene cadence not used: $(head -1 "$LAST_ERR")"
for s in 750 1000 1250 1462; do
    [ -f "$TMP/sc/checkpoint-$(printf %012d $s).h5" ] || fail "scene cadence: no step $s: $(ls "$TMP/sc")"
done
[ "$(count_ckpt "$TMP/sc")" -eq 4 ] || fail "scene keep 4: $(ls "$TMP/sc")"
same_result "$TMP/ref" "$TMP/sc"   # the run options are not part of the resolved scene

# a new run over an unfinished one is refused, nothing changed
expect_rc 4 "unfinished" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/u" --stop-at-step 500 --quiet
ls -l "$TMP/u" > "$TMP/u.before"
expect_rc 2 "new run over an unfinished one" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/u" --quiet
grep -q "holds the checkpoints of an unfinished run .*continue it with: dustdemd run --resume" "$LAST_ERR" ||
    fail "unfinished: $(cat "$LAST_ERR")"
ls -l "$TMP/u" > "$TMP/u.after"
cmp -s "$TMP/u.before" "$TMP/u.after" || fail "unfinished: the directory was changed"

# a new run over a finished one: the old checkpoints go to previous/
cp "$TMP/ref"/checkpoint-*.h5 "$TMP/"
expect_rc 0 "new run over a finished one" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/ref" --quiet
grep -q "moved to $TMP/ref/previous" "$LAST_ERR" || fail "finished: $(cat "$LAST_ERR")"
for f in "$TMP"/checkpoint-*.h5; do
    cmp -s "$f" "$TMP/ref/previous/$(basename "$f")" || fail "finished: $(basename "$f") not kept in previous/"
done
[ "$(count_ckpt "$TMP/ref")" -eq 2 ] || fail "finished: the new run's checkpoints"

# --resume-or-start
expect_rc 0 "resume-or-start, new" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/ros" --resume-or-start --quiet
same_result "$TMP/ref" "$TMP/ros"
expect_rc 4 "resume-or-start, stop" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/ros2" --resume-or-start \
    --stop-at-step 700 --quiet
expect_rc 0 "resume-or-start, resume" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/ros2" --resume-or-start --quiet
grep -q "resuming .* from checkpoint-000000000700.h5" "$LAST_ERR" || fail "resume-or-start did not resume"
same_result "$TMP/ref" "$TMP/ros2"
expect_rc 4 "other scene, stop" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/ros3" --stop-at-step 100 --quiet
sed 's/"seed": 3/"seed": 4/' "$TMP/s.json" > "$TMP/other.json"
expect_rc 2 "resume-or-start, another scene" "$DUSTDEMD" run "$TMP/other.json" --out "$TMP/ros3" --resume-or-start --quiet
grep -q "holds checkpoints of another scene" "$LAST_ERR" || fail "another scene: $(cat "$LAST_ERR")"

# a finished run of a scene with a "file" aggregate: nothing to do
ck=$(ls "$TMP/ref"/checkpoint-*.h5 | tail -n 1)
cat > "$TMP/file.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "path": "$ck", "select": "largest" } },
  "stop": { "max_time": 2e-9 } }
J
expect_rc 0 "file aggregate, first run" "$DUSTDEMD" run "$TMP/file.json" --out "$TMP/fa" --keep-finished snapshot \
    --quiet
cp "$TMP/fa/result.json" "$TMP/fa_result.json"
expect_rc 0 "file aggregate, resume-or-start" "$DUSTDEMD" run "$TMP/file.json" --out "$TMP/fa" --resume-or-start \
    --keep-finished snapshot
grep -q "holds the result of this scene already; nothing to do" "$LAST_ERR" ||
    fail "a finished file-aggregate run was not recognised: $(cat "$LAST_ERR")"
cmp -s "$TMP/fa/result.json" "$TMP/fa_result.json" || fail "the finished run's result.json was written again"

# usage
expect_rc 2 "--resume with a scene" "$DUSTDEMD" run "$TMP/s.json" --resume "$TMP/ros2"
expect_rc 2 "--resume with --out" "$DUSTDEMD" run --resume "$TMP/ros2" --out "$TMP/x"
expect_rc 2 "--keep 0" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/x" --keep 0
[ ! -e "$TMP/x" ] || fail "a refused command created a directory"
note ok
