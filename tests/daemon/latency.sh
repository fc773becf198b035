# latency.sh -- how fast the daemon answers status requests while a job
# runs (daemon_latency, latency.c): 2,000 back-to-back status requests for
# the running job.  Prints median / p90 / p99 / max; checks only that every
# request was answered and the job was running throughout most of them.
# The job computes while it is asked (a scene of hours: max_time 1e-2 s),
# and DUSTDEM_HOLD holds it at step 10^8 should any machine ever get there,
# so it is running through every request on any machine; it is cancelled.
. "$(dirname "$0")/lib.sh"
LATENCY=${EXTRA:?usage: sh latency.sh DUSTDEMD DUSTDEM SOURCE_DIR DAEMON_LATENCY}
N=${DUST_LATENCY_REQUESTS:-2000}

tiny_scene "$TMP/long.json" 5 1e-2
DUSTDEM_HOLD=lat-1/step:100000000 start_daemon s
id=$(client submit "$TMP/long.json" --id lat-1 2>/dev/null | head -n 1)
[ "$id" = lat-1 ] || fail "submit gave '$id'"
wait_for "$id" 'j["state"] == "running" and j["step"] > 0' 300
"$LATENCY" "$DUSTDEM_ENDPOINT" "$id" "$N" >"$TMP/latency.out" 2>"$TMP/latency.log" || fail "daemon_latency failed"
cat "$TMP/latency.out" >&2
grep -q "($N while the job was running)" "$TMP/latency.out" || fail "not every request while the job was running"
client cancel "$id" >/dev/null || fail "cancel failed"
stop_daemon s
note ok
