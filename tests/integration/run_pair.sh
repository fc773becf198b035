# run_pair.sh -- `dustdemd run examples/pair_8ms.json` writes a complete
# result.json; at 8 m/s (above the 5.95 m/s sticking threshold of
# docs/model.md §9) the pair separates, so stuck is false.
. "$(dirname "$0")/lib.sh"

out="$TMP/out/nested"
"$DUSTDEMD" run "$SRC/examples/pair_8ms.json" --out "$out" --threads 1 > "$TMP/run.out" 2> "$TMP/run.stderr" ||
    fail "exit $?"
check_result "$out/result.json" pair
[ ! -e "$out/.result.json.tmp" ] || fail "temporary file left behind"
grep -q '^outcome' "$TMP/run.out" || fail "no summary on stdout"
grep -q '^energy drift' "$TMP/run.out" || fail "no energy drift in the summary"
if have_python; then
    [ "$(json_get "$out/result.json" 'r["stuck"]')" = False ] || fail "stuck is not false"
    [ "$(json_get "$out/result.json" 'r["n_total"]')" = 2 ] || fail "n_total is not 2"
    [ "$(json_get "$out/result.json" 'r["scene"]["setup"]["relative_velocity"] == 8.0')" = True ] ||
        fail "scene.setup.relative_velocity is not 8"
    [ "$(json_get "$out/result.json" 'r["restitution"] > 0')" = True ] || fail "restitution is not positive"
else
    grep -q '"stuck":[[:space:]]*false' "$out/result.json" || fail "stuck is not false"
fi

# The resolved scene stored in the result is itself a valid scene.
if have_python; then
    json_get "$out/result.json" 'json.dumps(r["scene"])' > "$TMP/resolved.json"
    "$DUSTDEMD" run "$TMP/resolved.json" --out "$TMP/again" --threads 1 --quiet > /dev/null 2> "$TMP/again.stderr" ||
        fail "re-running the resolved scene: exit $?"
    grep -v '"wall_seconds"' "$out/result.json" > "$TMP/a"
    grep -v '"wall_seconds"' "$TMP/again/result.json" > "$TMP/b"
    cmp -s "$TMP/a" "$TMP/b" || fail "re-running the resolved scene gives another result"
fi
note ok
