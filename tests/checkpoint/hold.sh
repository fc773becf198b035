# hold.sh -- DUSTDEM_HOLD itself (daemon/state/hold.h), the hold points the
# other tests use instead of guessing this machine's speed:
#   step:N  the run writes progress.json (running, step N), then
#           DIR/hold.step-N holding "N", waits until the test removes it, then
#           goes on; the checkpoint due at N is written before it holds;
#   start   held at step 0 (its checkpoint written), also when resumed; a
#           resumed run does not hold at a step at or before its checkpoint;
#   end     held with result.json written, progress.json not yet done;
#   NAME/   holds only the run whose folder is named NAME;
#   a bad value is refused (exit 2, nothing written);
#   SIGTERM while held: checkpoint at N, exit 4 (at start: at step 0); at
#           end: exit 0, done;
#   a run held and released at every kind of point ends with the result of
#   a run never held, byte for byte but wall_seconds.
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json" # 1462 steps
run_ref "$TMP/ref" "$TMP/s.json"

# bg DIR [ARGS]: dustdemd run of s.json into DIR in the background (pid in $pid)
bg() {
    _d=$1
    shift
    "$DUSTDEMD" run "$TMP/s.json" --out "$_d" --quiet "$@" > /dev/null 2> "$_d.stderr" &
    pid=$!
}

# finish WANT WHAT: waits for $pid, checks its exit status
finish() {
    _rc=0
    wait "$pid" || _rc=$?
    [ "$_rc" -eq "$1" ] || fail "$2: exit $_rc, expected $1: $(cat "$d.stderr")"
}

# -- held and released at start, two steps and end: the result of a run never held
d="$TMP/all"
DUSTDEM_HOLD=start,step:300,step:301,end bg "$d" --checkpoint-every-steps 100
await_hold "$d" start "$pid"
[ "$(hold_step "$d" start)" = 0 ] || fail "hold.start holds '$(hold_step "$d" start)', not 0"
[ "$(json_get "$d/progress.json" 'r["state"], r["step"]')" = "('running', 0)" ] ||
    fail "held at start: $(cat "$d/progress.json")"
[ -f "$d/checkpoint-000000000000.h5" ] || fail "held at start without the checkpoint of step 0"
release "$d" start
await_hold "$d" step:300 "$pid"
[ "$(hold_step "$d" step:300)" = 300 ] || fail "hold.step-300 holds '$(hold_step "$d" step:300)'"
[ "$(json_get "$d/progress.json" 'r["state"], r["step"]')" = "('running', 300)" ] ||
    fail "held at step 300: $(cat "$d/progress.json")"
[ -f "$d/checkpoint-000000000300.h5" ] || fail "held at step 300 before its checkpoint was written"
[ ! -e "$d/checkpoint-000000000400.h5" ] || fail "held at step 300 with a checkpoint of step 400"
release "$d" step:300
await_hold "$d" step:301 "$pid"
[ "$(json_get "$d/progress.json" 'r["step"]')" = 301 ] || fail "held at step 301: $(cat "$d/progress.json")"
release "$d" step:301
await_hold "$d" end "$pid"
[ -f "$d/result.json" ] || fail "held at end without result.json"
[ "$(json_get "$d/progress.json" 'r["state"]')" = running ] || fail "held at end: $(cat "$d/progress.json")"
release "$d" end
finish 0 "held and released"
same_result "$TMP/ref" "$d"
[ "$(json_get "$d/progress.json" 'r["state"]')" = done ] || fail "released at end: $(cat "$d/progress.json")"
[ -z "$(ls "$d" | grep '^hold\.')" ] || fail "hold files left: $(ls "$d")"
note "held at start, steps 300 and 301, end; released: the same result"

# -- NAME/: only the run folder named so holds
d="$TMP/alpha"
DUSTDEM_HOLD=beta/step:300,alpha/step:500 bg "$d"
await_hold "$d" step:500 "$pid"
[ ! -e "$d/hold.step-300" ] || fail "alpha held at beta's step 300"
[ "$(json_get "$d/progress.json" 'r["step"]')" = 500 ] || fail "alpha held at step 500: $(cat "$d/progress.json")"
release "$d" step:500
finish 0 "alpha released"
same_result "$TMP/ref" "$d"
d="$TMP/gamma"
DUSTDEM_HOLD=beta/start,alpha/step:500 bg "$d"
finish 0 "gamma, named by no SPEC"
same_result "$TMP/ref" "$d"
note "NAME/ holds the run of that folder only"

# -- SIGTERM while held: a checkpoint of that step, exit 4; at end: done
d="$TMP/term"
DUSTDEM_HOLD=step:700 bg "$d"
await_hold "$d" step:700 "$pid"
kill -TERM "$pid"
finish 4 "SIGTERM held at step 700"
grep -q "stopped at step 700 (SIGTERM)" "$d.stderr" || fail "SIGTERM held at step 700: $(cat "$d.stderr")"
[ -f "$d/checkpoint-000000000700.h5" ] || fail "SIGTERM held at step 700: no checkpoint of step 700"
[ "$(json_get "$d/progress.json" 'r["state"], r["step"], r["exit_status"]')" = "('stopped', 700, 4)" ] ||
    fail "SIGTERM held at step 700: $(cat "$d/progress.json")"
[ ! -e "$d/hold.step-700" ] || fail "SIGTERM held at step 700: the hold file was left behind"
# resumed at step 700: step:700 and step:300 lie behind it, start holds again
DUSTDEM_HOLD=step:300,step:700,start "$DUSTDEMD" run --resume "$d" --quiet > /dev/null 2> "$d.stderr" &
pid=$!
await_hold "$d" start "$pid"
[ "$(hold_step "$d" start)" = 700 ] || fail "the resumed run held at start of step '$(hold_step "$d" start)', not 700"
kill -TERM "$pid"
finish 4 "SIGTERM held at the start of the resumed run"
grep -q "stopped at step 700 (SIGTERM)" "$d.stderr" || fail "SIGTERM at the resumed start: $(cat "$d.stderr")"
DUSTDEM_HOLD=step:300,step:700 expect_rc 0 "resumed past its hold steps" "$DUSTDEMD" run --resume "$d" --quiet
same_result "$TMP/ref" "$d"
d="$TMP/termend"
DUSTDEM_HOLD=end bg "$d"
await_hold "$d" end "$pid"
kill -TERM "$pid"
finish 0 "SIGTERM held at end"
same_result "$TMP/ref" "$d"
[ "$(json_get "$d/progress.json" 'r["state"], r["exit_status"]')" = "('done', 0)" ] ||
    fail "SIGTERM held at end: $(cat "$d/progress.json")"
note "SIGTERM while held: checkpoint and exit 4 at a step or start, done at end"

# -- a bad value is refused, nothing written
for bad in step:0 step:-3 step:x step: step:12x bogus start, ,start "start,,end" "a/" "/start" "a b/start" "a/b/start" "STEP:3"; do
    # (timeout: a value wrongly taken would hold for ever)
    DUSTDEM_HOLD=$bad expect_rc 2 "DUSTDEM_HOLD='$bad'" timeout "$HOLD_DEADLINE" "$DUSTDEMD" run "$TMP/s.json" \
        --out "$TMP/bad" --quiet
    grep -q "DUSTDEM_HOLD" "$LAST_ERR" || fail "DUSTDEM_HOLD='$bad': the message does not name it: $(cat "$LAST_ERR")"
    [ ! -e "$TMP/bad" ] || fail "DUSTDEM_HOLD='$bad': $TMP/bad was written"
done
note "bad values refused with exit 2"
note ok
