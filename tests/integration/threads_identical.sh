# threads_identical.sh -- --threads 1 and --threads 2 give byte-identical
# result.json apart from the wall_seconds line (dust.h: results are bitwise
# identical for any thread count), for a collision and for a pair.
. "$(dirname "$0")/lib.sh"

cat > "$TMP/tiny.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 8, "seed": 5,
             "aggregate": { "radius_over_r1": 5, "filling_factor": 0.4 } },
  "time_step": 0.05, "stop": { "max_time": 2.5e-7 } }
J
for scene in "$TMP/tiny.json" "$SRC/examples/pair_8ms.json"; do
    for t in 1 2; do
        "$DUSTDEMD" run "$scene" --out "$TMP/t$t" --threads $t --quiet > /dev/null 2> "$TMP/t$t.stderr" ||
            fail "$scene --threads $t: exit $?"
        grep -v '"wall_seconds"' "$TMP/t$t/result.json" > "$TMP/r$t.json"
    done
    [ "$(grep -c '"wall_seconds"' "$TMP/t1/result.json")" -eq 1 ] || fail "wall_seconds is not one line"
    cmp "$TMP/r1.json" "$TMP/r2.json" >&2 || {
        diff "$TMP/r1.json" "$TMP/r2.json" | head -20 >&2
        fail "$scene: results differ between 1 and 2 threads"
    }
done
note ok
