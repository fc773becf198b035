# lib.sh -- helpers for the checkpoint scripts (sourced, POSIX sh), on top of
# tests/integration/lib.sh ($DUSTDEMD, $SRC, $TMP, fail, note, json_get).
#
# Every script is called as `sh SCRIPT DUSTDEMD SOURCE_DIR CKPT_TOOL`.
#   $TOOL                         ckpt_tool (damage files, check XDMF)
#   write_scene FILE [MAX_TIME] [DAMPING] [CREATION]
#                                 the test collision: two R/r1 = 7 CPE
#                                 aggregates (274 particles) at 20 m/s, every
#                                 effect on, damping (default viscous 0.05);
#                                 they touch at step ~180, and contacts are
#                                 created and broken from there on; h = 0.05,
#                                 default max_time 2e-8 s = 1462 steps
#   run_ref DIR SCENE             an uninterrupted run into DIR (must exit 0)
#   same_result DIR_A DIR_B       result.json byte-equal but for wall_seconds
#   same_state FILE_A FILE_B      `dustdemd inspect --dump` byte-equal
#   final_ckpt DIR                the newest checkpoint file of DIR
#   expect_rc WANT WHAT CMD...    run CMD (stdout to $LAST_OUT, stderr to
#                                 $LAST_ERR), check its exit status
. "$(dirname "$0")/../integration/lib.sh"
TOOL=${3:?usage: sh SCRIPT DUSTDEMD SOURCE_DIR CKPT_TOOL}
export OMP_WAIT_POLICY=passive
unset DUSTDEM_FAULT

write_scene() {
    _damping=${3:-'{ "model": "viscous", "ratio": 0.05 }'}
    cat > "$1" <<J
{ "effects": { "damping": $_damping },
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 7, "filling_factor": 0.4 } },
  "time_step": 0.05, "contact_creation": "${4:-boundary}",
  "stop": { "max_time": ${2:-2e-8}, "when_decided": false } }
J
}

N_RC=0
expect_rc() {
    _want=$1
    _what=$2
    shift 2
    N_RC=$((N_RC + 1))
    LAST_ERR="$TMP/cmd$N_RC.stderr"
    LAST_OUT="$TMP/cmd$N_RC.out"
    _rc=0
    "$@" > "$LAST_OUT" 2> "$LAST_ERR" || _rc=$?
    [ "$_rc" -eq "$_want" ] || fail "$_what: exit $_rc, expected $_want"
}

run_ref() {
    expect_rc 0 "reference run" "$DUSTDEMD" run "$2" --out "$1" --quiet
}

same_result() {
    [ -f "$1/result.json" ] || fail "$1/result.json missing"
    [ -f "$2/result.json" ] || fail "$2/result.json missing"
    grep -v '"wall_seconds"' "$1/result.json" > "$TMP/ra.json"
    grep -v '"wall_seconds"' "$2/result.json" > "$TMP/rb.json"
    cmp -s "$TMP/ra.json" "$TMP/rb.json" || {
        diff "$TMP/ra.json" "$TMP/rb.json" | head -20 >&2
        fail "result.json of $1 and $2 differ"
    }
}

same_state() {
    "$DUSTDEMD" inspect --dump "$1" > "$TMP/da.txt" 2> "$TMP/dump.stderr" || fail "inspect --dump $1"
    "$DUSTDEMD" inspect --dump "$2" > "$TMP/db.txt" 2>> "$TMP/dump.stderr" || fail "inspect --dump $2"
    cmp -s "$TMP/da.txt" "$TMP/db.txt" || {
        diff "$TMP/da.txt" "$TMP/db.txt" | head -10 >&2
        fail "the states of $1 and $2 differ"
    }
}

final_ckpt() {
    ls "$1"/checkpoint-*.h5 2> /dev/null | sort | tail -1
}

count_ckpt() {
    ls "$1"/checkpoint-*.h5 2> /dev/null | wc -l | tr -d ' '
}
