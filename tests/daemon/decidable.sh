# decidable.sh -- the stopping rule's ETA in the job server's status
# (jobs[].decidable_step, decidable_time, eta_decidable_s; proto/PROTOCOL.md)
# and in `dustdem status` / `watch`, through a real daemon.
#   ahead   a pair that stops once decided, stop.min_time 4.5 ms of a 5 ms
#           run (about 1e9 steps): while it runs, decidable_step is the first
#           check at or after min_time (its time within one step of it) and
#           eta_decidable_s is the wall time to it at the reported rate, below
#           eta_s; status, the job table and watch say "decidable from t";
#   passed  the same with min_time 0: decidable_step is the first check, and
#           once the run is past it eta_decidable_s is gone and status says
#           the rule is checking (quiet_window 1 s keeps both undecided);
#   full    the same with when_decided false: none of the keys, and nothing
#           said about deciding early;
#   done    a small collision with the default rule ends decided at or after
#           its decidable step (result.json's decision), which its status
#           keeps, without an ETA.
# The pairs run 10^9 steps (hours: running until cancelled on any machine);
# every wait is on a condition (300 s deadlines), the watch's line included.
. "$(dirname "$0")/lib.sh"

pair_scene() { # FILE MIN_TIME WHEN_DECIDED
    cat >"$1" <<J
{ "setup": { "kind": "pair", "relative_velocity": 5 },
  "stop": { "max_time": 5e-3, "min_time": $2, "quiet_window": 1, "when_decided": $3 } }
J
}
pair_scene "$TMP/ahead.json" 4.5e-3 true
pair_scene "$TMP/passed.json" 0 true
pair_scene "$TMP/full.json" 0 false
tiny_scene "$TMP/tiny.json" 4
start_daemon s --workers 2

ahead=$(client submit "$TMP/ahead.json" --name ahead 2>/dev/null | head -n 1)
passed=$(client submit "$TMP/passed.json" --name passed 2>/dev/null | head -n 1)
[ -n "$ahead" ] && [ -n "$passed" ] || fail "submit failed"

# ahead: the ETA to the decidable step, while it lies ahead
wait_for "$ahead" 'j["state"] == "running" and j.get("eta_decidable_s") is not None' 300
client status "$ahead" --json >"$TMP/ahead.st" || fail "status --json failed"
python3 - "$TMP/ahead.st" <<'P' || fail "ahead: $(cat "$TMP/ahead.st")"
import sys, json
j = json.load(open(sys.argv[1]))["jobs"][0]
ds, dt, eta = j["decidable_step"], j["decidable_time"], j["eta_decidable_s"]
assert isinstance(ds, int) and j["step"] < ds <= j["max_steps"], j
step_dt = 5e-3 / j["max_steps"]  # dt, to within one step in 1e9
assert 4.5e-3 <= dt <= 4.5e-3 + 400 * step_dt, (dt, step_dt)  # a check comes every ~36 steps
assert abs(dt - ds * step_dt) <= 2 * step_dt, (dt, ds * step_dt)
want = (ds - j["step"]) / j["steps_per_s"]
assert abs(eta - want) <= 1e-9 * want, (eta, want)
assert j["eta_s"] > eta, (j["eta_s"], eta)
P
client status "$ahead" >"$TMP/ahead.txt" || fail "status failed"
grep -q "^state .*decidable from t 0.0045[0-9]* s (ETA [^)]*), at the latest ETA " "$TMP/ahead.txt" ||
    fail "status line, ahead: $(cat "$TMP/ahead.txt")"
grep -q "^decidable    from t 0.0045[0-9]* s (step [0-9,]*), the earliest the stopping rule can decide; ETA " \
    "$TMP/ahead.txt" || fail "status detail, ahead: $(cat "$TMP/ahead.txt")"
client watch "$ahead" --interval 0.2 2>"$TMP/watch.err" &
watch_pid=$!

# passed: the rule is checking, no ETA to it
wait_for "$passed" 'j["state"] == "running" and j["steps_per_s"] is not None and j["step"] > j["decidable_step"]' 300
client status "$passed" --json >"$TMP/passed.st" || fail "status --json failed"
[ "$(json "$TMP/passed.st" '(lambda j: j["decidable_step"] > 0 and j["decidable_time"] < 1e-9 and "eta_decidable_s" not in j and j["eta_s"] is not None)(r["jobs"][0])')" = True ] ||
    fail "passed: $(cat "$TMP/passed.st")"
client status "$passed" >"$TMP/passed.txt" || fail "status failed"
grep -q "^state .*rule checking since t [0-9.e-]* s, at the latest ETA " "$TMP/passed.txt" ||
    fail "status line, passed: $(cat "$TMP/passed.txt")"
grep -q "^decidable    .*; passed, the rule is checking$" "$TMP/passed.txt" ||
    fail "status detail, passed: $(cat "$TMP/passed.txt")"

# the job table: DECIDABLE (column 6) is the ETA ahead, "checking" past it
client status >"$TMP/table.txt" || fail "status (all) failed"
col() { awk -v id="$1" '$1 == id { print $6 }' "$TMP/table.txt"; }
head -n 1 "$TMP/table.txt" | grep -q "STEPS/S  *DECIDABLE  *ETA " || fail "table header: $(head -n 1 "$TMP/table.txt")"
[ "$(col "$passed")" = checking ] || fail "table, passed: $(cat "$TMP/table.txt")"
col "$ahead" | grep -Eq '^[0-9][0-9dhms.]*$' || fail "table, ahead: $(cat "$TMP/table.txt")"

watch_saw_ahead() { grep -q "^$ahead running .*decidable from t 0.0045" "$TMP/watch.err"; }
await "watch, ahead: a line with the decidable time" watch_saw_ahead
for id in "$ahead" "$passed"; do client cancel "$id" >/dev/null || fail "cancel $id failed"; done
wait "$watch_pid"

# full: nothing about deciding early
full=$(client submit "$TMP/full.json" --name full 2>/dev/null | head -n 1)
wait_for "$full" 'j["state"] == "running" and j["steps_per_s"] is not None' 300
client status "$full" --json >"$TMP/full.st" || fail "status --json failed"
[ "$(json "$TMP/full.st" '[k for k in r["jobs"][0] if "decidable" in k]')" = "[]" ] ||
    fail "full: decidable keys: $(cat "$TMP/full.st")"
client status "$full" >"$TMP/full.txt" || fail "status failed"
if grep -q "decidable\|rule checking" "$TMP/full.txt"; then
    fail "a when_decided false job talks about deciding early: $(cat "$TMP/full.txt")"
fi
grep -q "^state .*  ETA [^ ]*  N_lar" "$TMP/full.txt" || fail "status line, full: $(cat "$TMP/full.txt")"
client status >"$TMP/table.txt" || fail "status (all) failed"
[ "$(col "$full")" = -- ] || fail "table, full: $(cat "$TMP/table.txt")"
client cancel "$full" >/dev/null || fail "cancel $full failed"

# done: the decidable step stays, the ETA goes; the decision came at or after it
tiny=$(client submit "$TMP/tiny.json" 2>/dev/null | head -n 1)
client watch "$tiny" --interval 0.2 2>/dev/null || fail "watch of the collision exit $?"
client status "$tiny" --json >"$TMP/tiny.st" || fail "status --json failed"
client result "$tiny" --json >"$TMP/tiny.result" || fail "result failed"
python3 - "$TMP/tiny.st" "$TMP/tiny.result" <<'P' || fail "done: $(cat "$TMP/tiny.st")"
import sys, json
j = json.load(open(sys.argv[1]))["jobs"][0]
r = json.load(open(sys.argv[2]))
assert j["state"] == "done" and "eta_decidable_s" not in j, j
assert r["stopped_because"] == "decided" and r["decision"]["step"] == r["steps"] == j["step"], r["decision"]
assert 0 < j["decidable_step"] <= r["decision"]["step"], (j["decidable_step"], r["decision"])
assert r["decision"]["time"] >= j["decidable_time"] >= r["scene"]["stop"]["min_time"], (r["decision"], j)
P
stop_daemon s
note ok
