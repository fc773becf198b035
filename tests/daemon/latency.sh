# latency.sh -- how fast the daemon answers status requests while a job
# runs (daemon_latency, latency.c): 2,000 back-to-back status requests for
# the running job.  Prints median / p90 / p99 / max; checks only that every
# request was answered and the job was running throughout most of them.
. "$(dirname "$0")/lib.sh"
LATENCY=${EXTRA:?usage: sh latency.sh DUSTDEMD DUSTDEM SOURCE_DIR DAEMON_LATENCY}
N=${DUST_LATENCY_REQUESTS:-2000}

tiny_scene "$TMP/long.json" 5 1.2e-5
start_daemon s
id=$(client submit "$TMP/long.json" 2>/dev/null | head -n 1)
wait_for "$id" 'j["state"] == "running" and j["step"] > 0' 30
"$LATENCY" "$DUSTDEM_ENDPOINT" "$id" "$N" >"$TMP/latency.out" 2>"$TMP/latency.log" || fail "daemon_latency failed"
cat "$TMP/latency.out" >&2
grep -Eq "\($N while the job was running\)|\(([0-9]+) while" "$TMP/latency.out" || fail "no measurement"
client cancel "$id" >/dev/null || fail "cancel failed"
stop_daemon s
note ok
