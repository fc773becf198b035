# campaign_store.sh -- a campaign cancel whose state.json cannot be written,
# then retried once the disk is back (issue 17, defect 8): the failed cancel
# is an error reply that says so; the retry rewrites state.json (cancelled)
# and succeeds, instead of repeating the stale error without writing; a
# third cancel succeeds too; a restart finds the campaign cancelled.
# The write is made to fail by putting a folder where state.json goes: the
# store's rename onto it fails (EISDIR), for root as well.
. "$(dirname "$0")/lib.sh"

# every run holds at its start: the first runs and waits, the rest stay queued
export DUSTDEM_HOLD=start
start_daemon s --workers 1
cd="$TMP/s/campaigns/tiny"
client campaign submit "$SRC/tests/campaign/tiny.json" >"$TMP/sub.out" 2>"$TMP/sub.err" ||
    fail "campaign submit: $(cat "$TMP/sub.err")"
[ -f "$cd/state.json" ] || fail "no state.json after the submit"
[ "$(json "$cd/state.json" 'r["cancelled"]')" = False ] || fail "a new campaign's state.json says cancelled"

rm "$cd/state.json"
mkdir -p "$cd/state.json/in-the-way"
rc=0
client campaign cancel tiny >"$TMP/c1.out" 2>"$TMP/c1.err" || rc=$?
[ $rc -ne 0 ] || fail "a cancel whose state.json could not be written succeeded: $(cat "$TMP/c1.out")"
grep -q "could not store campaign 'tiny'" "$TMP/c1.err" || fail "the failed cancel says: $(cat "$TMP/c1.err")"

rm -r "$cd/state.json"
client campaign cancel tiny >"$TMP/c2.out" 2>"$TMP/c2.err" ||
    fail "the retried cancel failed once the disk was back: $(cat "$TMP/c2.err")"
grep -q "^tiny cancelled" "$TMP/c2.out" || fail "the retried cancel printed: $(cat "$TMP/c2.out")"
[ -f "$cd/state.json" ] || fail "the retried cancel did not rewrite state.json"
[ "$(json "$cd/state.json" 'r["cancelled"]')" = True ] || fail "the rewritten state.json does not say cancelled"
client campaign cancel tiny >"$TMP/c3.out" 2>"$TMP/c3.err" || fail "a third cancel failed: $(cat "$TMP/c3.err")"
client campaign status tiny --json >"$TMP/cs.json" || fail "campaign status"
[ "$(json "$TMP/cs.json" 'r["state"]')" = cancelled ] || fail "campaign state $(json "$TMP/cs.json" 'r["state"]')"

stop_daemon s
unset DUSTDEM_HOLD
start_daemon s --workers 1
client campaign status tiny --json >"$TMP/cs2.json" || fail "campaign status after a restart"
[ "$(json "$TMP/cs2.json" 'r["state"]')" = cancelled ] || fail "after a restart the campaign is $(json "$TMP/cs2.json" 'r["state"]')"
[ "$(json "$TMP/cs2.json" 'all(x["state"] == "cancelled" for x in r["runs"])')" = True ] ||
    fail "after a restart some run is not cancelled"
stop_daemon s
note ok
