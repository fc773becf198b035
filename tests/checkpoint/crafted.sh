# crafted.sh -- checkpoints and snapshots crafted to make the reader
# allocate (issue 17, defect 2) are refused cleanly: `dustdemd inspect` and
# `dustdemd run --resume` exit 2 with a message naming the field or the
# dataset, within a virtual-memory bound (ulimit -v) that a real file of
# the same scene reads in easily but that the allocations the file asks for
# would break.  Crafted (ckpt_tool set-column, empty-dataset):
#   contacts-2p61   n_contacts = 2^61, the per-contact datasets declaring
#                   2^61 rows and storing nothing (the count x element size
#                   product wraps: a heap overflow before the fix)
#   contacts-2p22   n_contacts = 2^22 likewise (408 MB allocated before the
#                   hash check refused it)
#   position-huge   N = 2^31 - 1 and /particles/all/position declaring
#                   (2^31 - 1, 3) with no data (a 48 GiB allocation)
#   per-sphere      n_contacts one above k N / 2 (k = 343 for equal spheres),
#                   below N (N - 1) / 2, for N = 2 x 400
#   x_ref-nodata    a chunked dataset of the right shape with no chunk
#                   stored (would read as fill values)
#   snapshot-huge   a snapshot whose position declares (2^31 - 1, 3) with no
#                   data, read as a "file" aggregate by `dustdemd run`
# The crafted checkpoints are also in tests/fuzz/corpus-hdf5 (made the same
# way by tests/fuzz/make_corpus.sh).
. "$(dirname "$0")/lib.sh"

LIMIT_KB=262144 # 256 MiB of address space: a real 22-particle checkpoint needs about 40
cat > "$TMP/s.json" <<J
{ "effects": { "damping": { "model": "viscous", "ratio": 0.05 } },
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 3, "filling_factor": 0.4 } },
  "time_step": 0.05, "stop": { "max_time": 2e-9, "when_decided": false } }
J
expect_rc 4 "base run" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/base" --checkpoint-every-steps 50 \
    --snapshot-every-steps 100 --stop-at-step 100 --quiet
good="$TMP/base/checkpoint-000000000100.h5"
[ -f "$good" ] || fail "no checkpoint at step 100"

# limited CMD...: CMD under the address-space bound (skipped, with a note,
# where the bound cannot apply: a sanitizer build reserves terabytes of
# shadow memory)
BOUND=yes
( ulimit -v $LIMIT_KB && exec "$DUSTDEMD" inspect "$good" ) > /dev/null 2>&1 || {
    BOUND=no
    note "a real checkpoint does not inspect under ulimit -v $LIMIT_KB (a sanitizer build?): checking the refusals without the memory bound"
}
limited() {
    if [ "$BOUND" = yes ]; then
        ( ulimit -v $LIMIT_KB && exec "$@" )
    else
        "$@"
    fi
}
expect_rc 0 "the real checkpoint under the bound" limited "$DUSTDEMD" inspect "$good"

contacts_datasets="/connectivity/contacts:2 /dustdem/restart/contacts/sqrt_q: /dustdem/restart/contacts/pointer_i:3
/dustdem/restart/contacts/pointer_j:3 /dustdem/restart/contacts/twist_angle: /dustdem/restart/contacts/normal_prev:3
/dustdem/restart/contacts/damping_force:"
craft_contacts() { # FILE M
    "$TOOL" set-column "$1" /dustdem/restart/integers n_contacts "$2" || return 1
    for e in $contacts_datasets; do
        "$TOOL" empty-dataset "$1" "${e%%:*}" "$2" ${e#*:} || return 1
    done
}
craft() { # NAME EXPECT CMD...: a copy of the good checkpoint, crafted by CMD FILE
    name=$1
    expect=$2
    shift 2
    f="$TMP/$name.h5"
    cp "$good" "$f"
    "$@" "$f" > "$TMP/craft-$name.out" 2>&1 || fail "$name: cannot craft the file: $(cat "$TMP/craft-$name.out")"
    expect_rc 2 "$name: inspect" limited "$DUSTDEMD" inspect "$f"
    grep -q "FAILED: .*$expect" "$LAST_OUT" || fail "$name: inspect says: $(cat "$LAST_OUT") $(cat "$LAST_ERR")"
    d="$TMP/d-$name"
    mkdir "$d"
    cp "$f" "$d/checkpoint-000000000100.h5"
    expect_rc 2 "$name: resume" limited "$DUSTDEMD" run --resume "$d" --quiet
    grep -q "skipping .*checkpoint-000000000100.h5.*$expect" "$LAST_ERR" ||
        fail "$name: resume says: $(cat "$LAST_ERR")"
    [ ! -e "$d/result.json" ] || fail "$name: a result was written"
    note "$name: refused ($expect) by inspect and resume, within ulimit -v $LIMIT_KB: $BOUND"
}
c61() { craft_contacts "$1" '2^61'; }
c22() { craft_contacts "$1" '2^22'; }
huge_position() {
    "$TOOL" set-column "$1" /dustdem/restart/integers n 2147483647 &&
        "$TOOL" empty-dataset "$1" /particles/all/position 2147483647 3
}
x_ref_nodata() { "$TOOL" empty-dataset "$1" /dustdem/restart/x_ref 22 3; }

craft contacts-2p61 "/dustdem/restart/integers n_contacts = 2305843009213693952 is more than" c61
craft contacts-2p22 "/dustdem/restart/integers n_contacts = 4194304 is more than" c22
craft position-huge "dataset /particles/all/position stores 0 chunks of the [0-9]* its shape needs" huge_position
craft x_ref-nodata "dataset /dustdem/restart/x_ref stores 0 chunks of the 1 its shape needs" x_ref_nodata

# the per-sphere bound: N = 2 x 400 equal spheres may have at most 343 N / 2
# = 137200 contacts (checkpoint.h), fewer than the N (N - 1) / 2 pairs
cat > "$TMP/big.json" <<J
{ "effects": { "damping": { "model": "viscous", "ratio": 0.05 } },
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 10, "filling_factor": 0.4 } },
  "time_step": 0.05, "stop": { "max_time": 2e-9, "when_decided": false } }
J
expect_rc 4 "big run" "$DUSTDEMD" run "$TMP/big.json" --out "$TMP/big" --stop-at-step 1 --quiet
bigck=$(final_ckpt "$TMP/big")
nbig=$("$DUSTDEMD" inspect "$bigck" | sed -n 's/^particles *\([0-9]*\) .*/\1/p')
[ "$nbig" -gt 344 ] || fail "the big scene has $nbig particles, too few for the per-sphere bound"
most=$((343 * nbig / 2))
over=$((most + 1))
cp "$bigck" "$TMP/per-sphere.h5"
craft_contacts "$TMP/per-sphere.h5" $over > /dev/null 2>&1 || fail "cannot craft per-sphere"
expect_rc 2 "per-sphere: inspect" limited "$DUSTDEMD" inspect "$TMP/per-sphere.h5"
grep -q "n_contacts = $over is more than the $most contacts N = $nbig spheres of these radii can have" "$LAST_OUT" ||
    fail "per-sphere: $(cat "$LAST_OUT")"
note "per-sphere: $over contacts of $nbig spheres refused (at most $most)"

# a snapshot declaring 2^31 - 1 particles with no data, as a "file" aggregate
snap="$TMP/huge-snapshot.h5"
cp "$TMP/base/snapshots/snapshot-000000000100.h5" "$snap"
"$TOOL" empty-dataset "$snap" /particles/all/position 2147483647 3 > /dev/null 2>&1 || fail "cannot craft the snapshot"
cat > "$TMP/agg.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "path": "$snap" } } }
J
expect_rc 2 "snapshot-huge: run" limited "$DUSTDEMD" run "$TMP/agg.json" --out "$TMP/agg" --quiet
grep -q "scene.setup.aggregate.path: .*huge-snapshot.h5: dataset /particles/all/position stores 0 chunks" "$LAST_ERR" ||
    fail "snapshot-huge: $(cat "$LAST_ERR")"
note "snapshot-huge: refused"
note ok
