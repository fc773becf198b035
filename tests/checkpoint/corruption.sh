# corruption.sh -- damaged checkpoints are refused with a message that says
# why, the resume falls back to the previous one and still ends bitwise
# equal, and nothing valid (or damaged) is overwritten or deleted: the
# damaged file is kept, renamed aside (*.rejected) when the resumed run
# reaches its step.  Damage: a flipped byte in a dataset chunk (fletcher32),
# a truncated file, a missing dataset, another schema version, another
# build of the model, a file that is not HDF5, an empty file; then random
# byte flips anywhere (each refused, or -- bytes HDF5 does not use --
# accepted with the identical state, never a crash); an empty directory, a
# directory of only bad files.  The random offsets are printed with their seed
# (replay: CKPT_FLIP_SEED=...).
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json"
run_ref "$TMP/ref" "$TMP/s.json"
expect_rc 4 "base run" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/base" --checkpoint-every-steps 300 --keep 3 \
    --stop-at-step 900 --quiet
for s in 300 600 900; do
    [ -f "$TMP/base/checkpoint-000000000$s.h5" ] || fail "base: no checkpoint at step $s"
done
[ "$(count_ckpt "$TMP/base")" -eq 3 ] || fail "base: keep 3 not honoured"
"$DUSTDEMD" inspect --dump "$TMP/base/checkpoint-000000000900.h5" > "$TMP/pristine.dump" || fail "dump"
model=$("$DUSTDEMD" inspect "$TMP/base/checkpoint-000000000900.h5" | sed -n 's/.*model \(m[0-9a-f]*\).*/\1/p')
[ -n "$model" ] || fail "inspect shows no model id"

# damage NAME EXPECT CMD...: damage checkpoint-900 of a copy, check the
# refusal, the fallback to 600, the result, and that the damaged file is kept
damage() {
    name=$1
    expect=$2
    shift 2
    d="$TMP/d-$name"
    rm -rf "$d"
    cp -r "$TMP/base" "$d"
    f="$d/checkpoint-000000000900.h5"
    "$@" "$f" > "$TMP/damage-$name.out" 2>&1 || fail "$name: cannot damage the file"
    cp "$f" "$TMP/damaged-$name.h5"
    expect_rc 2 "$name: inspect" "$DUSTDEMD" inspect "$f"
    grep -q "FAILED: .*$expect" "$LAST_OUT" || fail "$name: inspect says: $(cat "$LAST_OUT")"
    expect_rc 0 "$name: resume" "$DUSTDEMD" run --resume "$d" --quiet
    grep -q "skipping .*checkpoint-000000000900.h5.*$expect" "$LAST_ERR" ||
        fail "$name: the skip is not reported with its reason: $(cat "$LAST_ERR")"
    grep -q "resuming .* from checkpoint-000000000600.h5" "$LAST_ERR" || fail "$name: no fallback to step 600"
    same_result "$TMP/ref" "$d"
    same_state "$(final_ckpt "$TMP/ref")" "$(final_ckpt "$d")"
    cmp -s "$d/checkpoint-000000000900.h5.rejected" "$TMP/damaged-$name.h5" ||
        fail "$name: the damaged file was not kept as checkpoint-000000000900.h5.rejected"
    note "$name: refused ($expect), fell back to step 600, kept aside"
}

flip_position() { "$TOOL" flip-chunk "$1" /particles/all/position; }
flip_history() { "$TOOL" flip-chunk "$1" /dustdem/restart/contacts/pointer_i; }
flip_pairs() { "$TOOL" flip-chunk "$1" /connectivity/contacts; }
truncate_half() { size=$(wc -c < "$1"); head -c $((size / 2)) "$1" > "$1.cut" && mv "$1.cut" "$1"; }
truncate_tail() { size=$(wc -c < "$1"); head -c $((size - 1)) "$1" > "$1.cut" && mv "$1.cut" "$1"; }
drop_dataset() { "$TOOL" delete "$1" /dustdem/restart/x_ref; }
drop_history() { "$TOOL" delete "$1" /dustdem/restart/contacts/twist_angle; }
schema_5() { "$TOOL" set-i32 "$1" /dustdem/restart schema_version 5 0; }
other_model() { "$TOOL" set-str "$1" /dustdem/restart model_id m0123456789abcdef; }
other_version() { "$TOOL" set-str "$1" /dustdem/restart dust_version 9.9.9; }
not_hdf5() { echo "not an HDF5 file" > "$1"; }
empty_file() { : > "$1"; }

damage flip-position "dataset /particles/all/position cannot be read" flip_position
damage flip-history "dataset /dustdem/restart/contacts/pointer_i cannot be read" flip_history
damage flip-pairs "dataset /connectivity/contacts cannot be read" flip_pairs
damage truncated-half "does not open as HDF5" truncate_half
damage truncated-tail "does not open as HDF5" truncate_tail
damage missing-dataset "dataset /dustdem/restart/x_ref is missing" drop_dataset
damage missing-history "dataset /dustdem/restart/contacts/twist_angle is missing" drop_history
damage schema "schema version 5.0; this build reads schema 4.x only: refused" schema_5
damage model "model m0123456789abcdef); this is dustdem [0-9.]* (model $model): refused" other_model
damage version "written by dustdem 9.9.9 .*: refused" other_version
damage not-hdf5 "does not open as HDF5" not_hdf5
damage empty-file "is empty" empty_file

# random byte flips anywhere in the file: refused, or accepted with the same
# state (a byte HDF5 does not use); never a crash
f="$TMP/base/checkpoint-000000000900.h5"
size=$(wc -c < "$f")
seed=${CKPT_FLIP_SEED:-$(od -An -N2 -tu2 /dev/urandom | tr -d " ")}
offsets=$(awk -v s="$seed" -v n="$size" 'BEGIN { srand(s); for (i = 0; i < 40; i++) printf "%d ", int(rand() * n) }')
refused=0
accepted=0
for off in $offsets; do
    cp "$f" "$TMP/flip.h5"
    printf '\377' | dd of="$TMP/flip.h5" bs=1 seek="$off" conv=notrunc 2> /dev/null
    cmp -s "$f" "$TMP/flip.h5" && continue
    rc=0
    "$DUSTDEMD" inspect --dump "$TMP/flip.h5" > "$TMP/flip.dump" 2> "$TMP/flip.err" || rc=$?
    case $rc in
    0)
        cmp -s "$TMP/flip.dump" "$TMP/pristine.dump" || fail "byte $off (seed $seed): accepted with another state"
        accepted=$((accepted + 1)) ;;
    2) refused=$((refused + 1)) ;;
    *) fail "byte $off (seed $seed): inspect exit $rc: $(cat "$TMP/flip.err")" ;;
    esac
done
note "random flips (seed $seed): $refused refused, $accepted in unused bytes (state identical)"
[ "$refused" -gt 0 ] || fail "no random flip was refused"

# an empty directory; a missing one; a directory of bad files only
mkdir "$TMP/empty"
expect_rc 2 "empty directory" "$DUSTDEMD" run --resume "$TMP/empty" --quiet
grep -q "holds no checkpoint" "$LAST_ERR" || fail "empty directory: $(cat "$LAST_ERR")"
expect_rc 2 "missing directory" "$DUSTDEMD" run --resume "$TMP/nowhere" --quiet
grep -q "is not a directory" "$LAST_ERR" || fail "missing directory: $(cat "$LAST_ERR")"
d="$TMP/allbad"
cp -r "$TMP/base" "$d"
"$TOOL" flip-chunk "$d/checkpoint-000000000900.h5" /particles/all/velocity > /dev/null || fail "flip"
truncate_half "$d/checkpoint-000000000600.h5"
schema_5 "$d/checkpoint-000000000300.h5" || fail "schema"
for s in 300 600 900; do cp "$d/checkpoint-000000000$s.h5" "$TMP/allbad-$s.h5"; done
expect_rc 2 "all bad" "$DUSTDEMD" run --resume "$d" --quiet
grep -q "no valid checkpoint: all 3 refused" "$LAST_ERR" || fail "all bad: $(cat "$LAST_ERR")"
[ "$(grep -c skipping "$LAST_ERR")" -eq 3 ] || fail "all bad: not every file reported"
for s in 300 600 900; do
    cmp -s "$d/checkpoint-000000000$s.h5" "$TMP/allbad-$s.h5" || fail "all bad: step $s was changed"
done
[ ! -e "$d/result.json" ] || fail "all bad: a result was written"
# and a new run into that directory is refused rather than replacing them
expect_rc 2 "new run over bad files" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --quiet
grep -q "fail their checks" "$LAST_ERR" || fail "new run over bad files: $(cat "$LAST_ERR")"
note ok
