# run_collision.sh -- a collision of two tiny CPE aggregates runs to the end
# and writes a complete result.json with both aggregate reports.
. "$(dirname "$0")/lib.sh"

cat > "$TMP/tiny.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 5, "seed": 3,
             "aggregate": { "radius_over_r1": 4, "filling_factor": 0.4 } } }
J
out="$TMP/out"
"$DUSTDEMD" run "$TMP/tiny.json" --out "$out" --threads 1 > "$TMP/run.out" 2> "$TMP/run.stderr" || fail "exit $?"
check_result "$out/result.json" collision
grep -q '^outcome' "$TMP/run.out" || fail "no summary on stdout"
if have_python; then
    # N = round(0.4 * 4^3) = 26 per aggregate (docs/model.md §14)
    [ "$(json_get "$out/result.json" 'r["n_total"]')" = 52 ] || fail "n_total is not 52"
    [ "$(json_get "$out/result.json" 'r["aggregates"][0]["n"]')" = 26 ] || fail "aggregate n is not 26"
    [ "$(json_get "$out/result.json" 'r["aggregates"][0]["components"]')" = 1 ] || fail "aggregate not connected"
    [ "$(json_get "$out/result.json" 'sum(r["fragments"]) == r["n_total"]')" = True ] ||
        fail "fragment sizes do not add up to n_total"
    [ "$(json_get "$out/result.json" 'r["outcome"] in ("sticking", "bouncing", "fragmentation")')" = True ] ||
        fail "bad outcome"
fi
note ok
