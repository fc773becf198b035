# cli_basics.sh -- dustdemd --version / --help / run --help, and usage errors
# (exit 2, nothing written).
. "$(dirname "$0")/lib.sh"

"$DUSTDEMD" --version > "$TMP/v.out" 2> "$TMP/v.stderr" || fail "--version exit $?"
grep -q '^dustdemd [0-9]' "$TMP/v.out" || fail "--version output: $(cat "$TMP/v.out")"

"$DUSTDEMD" --help > "$TMP/h.out" 2> "$TMP/h.stderr" || fail "--help exit $?"
grep -q 'run' "$TMP/h.out" || fail "--help does not list the run verb"

"$DUSTDEMD" run --help > "$TMP/rh.out" 2> "$TMP/rh.stderr" || fail "run --help exit $?"
grep -q -- '--out DIR' "$TMP/rh.out" || fail "run --help lacks --out"
grep -q 'setup.aggregate.filling_factor' "$TMP/rh.out" || fail "run --help lacks the scene keys"

expect_usage() {
    what=$1
    shift
    rc=0
    "$@" > "$TMP/u.out" 2> "$TMP/u.stderr" || rc=$?
    [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2"
    [ -s "$TMP/u.stderr" ] || fail "$what: no message on stderr"
}
expect_usage "no verb" "$DUSTDEMD"
expect_usage "unknown verb" "$DUSTDEMD" frobnicate
expect_usage "run without --out" "$DUSTDEMD" run "$SRC/examples/pair_8ms.json"
expect_usage "run without a scene" "$DUSTDEMD" run --out "$TMP/o1"
expect_usage "--threads 0" "$DUSTDEMD" run "$SRC/examples/pair_8ms.json" --out "$TMP/o2" --threads 0
expect_usage "--threads x" "$DUSTDEMD" run "$SRC/examples/pair_8ms.json" --out "$TMP/o3" --threads x
expect_usage "unknown option" "$DUSTDEMD" run "$SRC/examples/pair_8ms.json" --out "$TMP/o4" --fast
expect_usage "missing scene file" "$DUSTDEMD" run "$TMP/nonexistent.json" --out "$TMP/o5"
for d in o1 o2 o3 o4 o5; do
    [ ! -e "$TMP/$d" ] || fail "a refused command created $d"
done
note ok
