# curve.sh -- security.  Listening beyond loopback without CURVE is refused
# (exit 2, nothing bound).  With CURVE (server key from a file, allowed
# client keys from a directory, a ZAP handler): a listed key gets in, an
# unknown key and a plain client get no answer (the client gives up with
# exit 1); removing a key from the directory shuts that client out from
# its next connection.  Loopback TCP with a free port (tcp://127.0.0.1:*).
. "$(dirname "$0")/lib.sh"

"$DUSTDEMD" serve --state "$TMP/open" --bind "tcp://0.0.0.0:*" >"$TMP/open.log" 2>&1
rc=$?
[ $rc -eq 2 ] || fail "a non-loopback bind without CURVE exited $rc, not 2"
grep -q "without CURVE" "$TMP/open.log" || fail "no reason given for the refusal"

mkdir "$TMP/keys" "$TMP/allowed"
for k in server alice mallory; do
    "$DUSTDEM" keygen "$TMP/keys/$k" >/dev/null || fail "keygen $k"
done
[ "$(stat -c %a "$TMP/keys/alice.key")" = 600 ] || fail "a secret key file is not mode 600"
cp "$TMP/keys/alice.pub" "$TMP/allowed/"
start_daemon_curve() {
    "$DUSTDEMD" serve --state "$TMP/c" --bind "tcp://127.0.0.1:*" --curve-secret "$TMP/keys/server.key" \
        --curve-clients "$TMP/allowed" >>"$TMP/c.log" 2>&1 &
    PID_c=$!
    DAEMON_PIDS="$DAEMON_PIDS $PID_c"
    i=0
    while [ ! -s "$TMP/c/endpoint" ] && [ $i -lt 100 ]; do sleep 0.05; i=$((i + 1)); done
    DUSTDEM_ENDPOINT=$(cat "$TMP/c/endpoint")
    export DUSTDEM_ENDPOINT
}
start_daemon_curve
echo "$DUSTDEM_ENDPOINT" | grep -Eq '^tcp://127\.0\.0\.1:[0-9]+$' || fail "endpoint '$DUSTDEM_ENDPOINT'"

as() {
    who=$1
    shift
    "$DUSTDEM" --timeout 1 --retries 1 --server-key "$TMP/keys/server.pub" --key "$TMP/keys/$who.key" "$@"
}
ok=0
for i in 1 2 3 4 5 6 7 8 9 10; do
    if as alice ping >/dev/null 2>&1; then ok=1; break; fi
    sleep 0.2
done
[ $ok -eq 1 ] || fail "an allowed key was refused"
as mallory ping >/dev/null 2>"$TMP/mallory.err"
rc=$?
[ $rc -eq 1 ] || fail "an unknown key got exit $rc, not 1"
"$DUSTDEM" --timeout 1 --retries 0 ping >/dev/null 2>&1
rc=$?
[ $rc -eq 1 ] || fail "a plain client got exit $rc, not 1"
grep -q "refused unknown client key" "$TMP/c.log" || fail "the daemon did not log the refusal"
as alice submit "$SRC/examples/pair_8ms.json" --id pair >/dev/null 2>&1 || fail "alice cannot submit"
rm "$TMP/allowed/alice.pub"
as alice ping >/dev/null 2>&1
rc=$?
[ $rc -eq 1 ] || fail "a removed key still got in (exit $rc)"
cp "$TMP/keys/alice.pub" "$TMP/allowed/"
as alice status pair >/dev/null 2>&1 || fail "a re-added key was refused"
kill -TERM "$PID_c"
wait "$PID_c" || fail "the CURVE daemon did not stop cleanly"
note ok
