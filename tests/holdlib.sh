# holdlib.sh -- waiting on conditions, and runs held at named points
# (DUSTDEM_HOLD, daemon/state/hold.h), for the test scripts (sourced, POSIX
# sh, by tests/integration/lib.sh and tests/daemon/lib.sh; `fail` is theirs).
#
# A test never guesses how fast this machine is: a run it must catch "still
# running" is held at a named point until the test releases it (or kills or
# stops it there), and every wait is on a condition with a generous deadline
# that fails only when the condition really does not come.
#   $HOLD_DEADLINE               the deadline of every wait here (default 300 s)
#   await WHAT CMD...            polls CMD (0.05 s) until it succeeds; fails
#                                "WHAT: not within N s" after $HOLD_DEADLINE
#   hold_file DIR POINT          the file a run in DIR held at POINT writes
#                                (POINT as in DUSTDEM_HOLD: step:N, start, end,
#                                an optional NAME/ before it ignored)
#   held DIR POINT               the run in DIR is held at POINT now
#   await_hold DIR POINT [PID]   waits until the run in DIR holds at POINT;
#                                with PID, fails at once when that process ends
#                                first
#   release DIR POINT            lets the run held at POINT go on
#   hold_step DIR POINT          the step a held run holds at (the hold file's
#                                content)
HOLD_DEADLINE=${HOLD_DEADLINE:-300}

await() {
    _aw_what=$1
    shift
    _aw_t0=$(date +%s)
    until "$@"; do
        [ $(($(date +%s) - _aw_t0)) -lt "$HOLD_DEADLINE" ] || fail "$_aw_what: not within $HOLD_DEADLINE s"
        sleep 0.05
    done
}

hold_file() {
    _hf=${2#*/}
    case $_hf in
        step:*) echo "$1/hold.step-${_hf#step:}" ;;
        *) echo "$1/hold.$_hf" ;;
    esac
}

held() {
    [ -f "$(hold_file "$1" "$2")" ]
}

# _hold_gone PID: the process has ended (gone, or a zombie not yet reaped)
_hold_gone() {
    _hg=$(ps -o stat= -p "$1" 2> /dev/null | tr -d ' ')
    [ -z "$_hg" ] || [ "${_hg#Z}" != "$_hg" ]
}

await_hold() {
    _ah_f=$(hold_file "$1" "$2")
    _ah_t0=$(date +%s)
    until [ -f "$_ah_f" ]; do
        if [ -n "${3:-}" ] && _hold_gone "$3"; then
            [ -f "$_ah_f" ] || fail "the run in $1 ended before it held at $2"
        fi
        [ $(($(date +%s) - _ah_t0)) -lt "$HOLD_DEADLINE" ] || fail "the run in $1 did not hold at $2 within $HOLD_DEADLINE s"
        sleep 0.05
    done
}

release() {
    rm -f "$(hold_file "$1" "$2")"
}

hold_step() {
    cat "$(hold_file "$1" "$2")" 2> /dev/null
}
