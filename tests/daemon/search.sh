# search.sh -- a threshold-search campaign (issue 20) through a real daemon:
# two groups of pair scenes (ice and silicate monomers, the `vary` of
# material), the sticking velocity searched along setup.relative_velocity
# (pairs stick slowly and bounce fast; each run takes well under a second).
#   - uninterrupted: the search runs to done; every group stopped and done,
#     its runs the slots 1..n with ids <name>-p<g>-r<k>, every x inside the
#     range, the x_c of each group inside its 68 % interval, the text status
#     shows the search's table; campaign report's threshold.csv has the
#     status's x_c, sd and intervals; the campaign_list counts only the
#     chosen runs;
#   - the same file driven without a server (dustdemd campaign next, then
#     dustdemd run of what it chose, round by round) makes the same runs,
#     x and outcomes (one spec, report_search_spec, in both drivers);
#   - SIGKILL mid-search: a fresh daemon holds slot 5 of group 0 at its start
#     (DUSTDEM_HOLD), is killed there, restarted on its state directory
#     without the hold, and the search ends with the same run ids, the same x
#     (bit for bit, "%.17g") and the same outcomes as the uninterrupted one,
#     the slots chosen before the kill kept (logged "chosen again");
#   - a repeated submit of the same file changes nothing;
#   - cancel: a search cancelled while its first run is held ends cancelled
#     and makes no job after the cancel; one run cancelled on its own counts
#     as a run without an outcome and the search goes on to done;
#   - bad search blocks are refused through the client, exit 2, naming the
#     field, and leave no file: unknown key, a non-numeric key, range outside
#     the key's limits, budget 0, search.key also in vary.
. "$(dirname "$0")/lib.sh"

cat >"$TMP/pv.json" <<'J'
{ "name": "pv",
  "scene": { "setup": { "kind": "pair" } },
  "vary": { "material": ["ice", "silicate"] },
  "search": { "key": "setup.relative_velocity", "range": [0.05, 20], "budget": 8, "batch": 2, "precision": 0.5 } }
J

campaign_state() { # NAME: its state, or "" when the status cannot be had
    client campaign status "$1" --json >"$TMP/cs-$1.json" 2>/dev/null && json "$TMP/cs-$1.json" 'r["state"]'
}
campaign_done() {
    [ "$(campaign_state "$1")" = done ]
}
# the runs of a status reply, one "job x outcome" line each, x as %.17g
runs_table() {
    python3 - "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
for x in sorted(r["runs"], key=lambda x: x["job"]):
    print(x["job"], "%.17g" % x["x"], x.get("outcome", ""), x["state"])
PY
}

# ---- uninterrupted
start_daemon ref --workers 2
client campaign submit "$TMP/pv.json" >"$TMP/sub.out" 2>"$TMP/sub.err" || fail "submit: $(cat "$TMP/sub.err")"
[ "$(head -n 1 "$TMP/sub.out")" = pv ] || fail "submit printed: $(cat "$TMP/sub.out")"
await "the search done" campaign_done pv
client campaign status pv --json >"$TMP/ref.json" || fail "campaign status"
runs_table "$TMP/ref.json" >"$TMP/ref.txt"
python3 - "$TMP/ref.json" <<'PY' || fail "the finished search: $(cat "$TMP/ref.json")"
import json, sys
r = json.load(open(sys.argv[1]))
groups, runs = r["groups"], r["runs"]
assert [g["point"] for g in groups] == [0, 1], groups
for g in groups:
    assert g["stopped"] and g["done"] and g["phase"] in ("precision", "budget"), g
    mine = sorted((x for x in runs if x["point"] == g["point"]), key=lambda x: x["run"])
    assert [x["run"] for x in mine] == list(range(1, len(mine) + 1)), mine
    assert [x["job"] for x in mine] == ["pv-p%d-r%d" % (g["point"], k) for k in range(1, len(mine) + 1)], mine
    assert g["runs"] == len(mine) == g["finished"] and 2 <= len(mine) <= 8, g
    assert all(x["state"] == "done" and 0.05 <= x["x"] <= 20 for x in mine), mine
    assert g["successes"] + g["failures"] == len(mine), g
    assert g["successes"] == sum(x["outcome"] == "sticking" for x in mine), g
    assert g["ci68_lo"] <= g["x_c"] <= g["ci68_hi"] and g["ci95_lo"] <= g["ci68_lo"], g
    assert g["ci68_hi"] <= g["ci95_hi"] and g["x_sd"] > 0, g
    # pairs bounce fast and stick slowly: every sticking x below every bouncing one
    st = [x["x"] for x in mine if x["outcome"] == "sticking"]
    bo = [x["x"] for x in mine if x["outcome"] != "sticking"]
    assert not st or not bo or max(st) < min(bo), mine
PY
client campaign status pv >"$TMP/ref-status.txt" || fail "campaign status (text)"
grep -q "^search setup.relative_velocity in \[0.05, 20\]" "$TMP/ref-status.txt" || fail "$(cat "$TMP/ref-status.txt")"
grep -q '^p1 .*material = "silicate".*stopped: ' "$TMP/ref-status.txt" || fail "$(cat "$TMP/ref-status.txt")"
# the report (report/report_search.h) from the daemon's results: threshold.csv's x_c and sd those of the status
client campaign report pv --out "$TMP/rep" --no-figures >"$TMP/rep.out" 2>"$TMP/rep.err" ||
    fail "campaign report: $(cat "$TMP/rep.err")"
python3 - "$TMP/ref.json" "$TMP/rep/threshold.csv" <<'PY' || fail "threshold.csv: $(cat "$TMP/rep/threshold.csv")"
import csv, json, sys
groups = json.load(open(sys.argv[1]))["groups"]
rows = list(csv.DictReader(open(sys.argv[2])))
assert len(rows) == len(groups) == 2, rows
for g, row in zip(groups, rows):
    assert int(row["point"]) == g["point"] and int(row["runs_used"]) == g["runs"], (g, row)
    assert float(row["x_c"]) == g["x_c"] and float(row["sd"]) == g["x_sd"], (g, row)
    assert float(row["ci68_lo"]) == g["ci68_lo"] and float(row["ci95_hi"]) == g["ci95_hi"], (g, row)
PY
client campaign list --json >"$TMP/list.json" || fail "campaign list"
[ "$(json "$TMP/list.json" 'r["campaigns"][0]["runs"]')" = "$(json "$TMP/ref.json" 'len(r["runs"])')" ] ||
    fail "campaign list counts other runs than the chosen ones: $(cat "$TMP/list.json")"
# the same file again: the same campaign, no new job
client list --json >"$TMP/jobs1.json" || fail "list"
client campaign submit "$TMP/pv.json" >/dev/null 2>&1 || fail "a repeated submit"
client list --json >"$TMP/jobs2.json" || fail "list"
[ "$(json "$TMP/jobs1.json" 'len(r["jobs"])')" = "$(json "$TMP/jobs2.json" 'len(r["jobs"])')" ] ||
    fail "a repeated submit made jobs"
stop_daemon ref
note "uninterrupted: $(wc -l <"$TMP/ref.txt") runs"

# ---- the same search without a server (dustdemd campaign next + dustdemd run, round by round): the same runs
mkdir "$TMP/off"
i=0
while :; do
    "$DUSTDEMD" campaign next "$TMP/pv.json" --runs "$TMP/off" >"$TMP/next.out" 2>&1 || fail "campaign next: $(cat "$TMP/next.out")"
    grep -q "search done" "$TMP/next.out" && break
    [ -s "$TMP/off/next.txt" ] || fail "campaign next chose nothing and is not done: $(cat "$TMP/next.out")"
    for id in $(cat "$TMP/off/next.txt"); do
        "$DUSTDEMD" run "$TMP/off/$id/scene.json" --out "$TMP/off/$id" --quiet >/dev/null 2>&1 || fail "run $id"
    done
    i=$((i + 1))
    [ $i -lt 40 ] || fail "campaign next did not end in 40 rounds"
done
python3 - "$TMP/off" >"$TMP/off.txt" <<'PY' || fail "reading the offline runs"
import json, os, sys
d = sys.argv[1]
for job in sorted(open(os.path.join(d, "runs.txt")).read().split()):
    x = json.load(open(os.path.join(d, job, "scene.json")))["setup"]["relative_velocity"]
    print(job, "%.17g" % x, json.load(open(os.path.join(d, job, "result.json")))["outcome"], "done")
PY
cmp -s "$TMP/ref.txt" "$TMP/off.txt" || {
    diff "$TMP/ref.txt" "$TMP/off.txt" >&2
    fail "campaign next made other runs than the server"
}
note "without a server: the same $(wc -l <"$TMP/off.txt") runs in $i rounds"

# ---- SIGKILL mid-search, restart, the same search
DUSTDEM_HOLD=pv-p0-r5/start start_daemon kill --workers 2
client campaign submit "$TMP/pv.json" >/dev/null 2>&1 || fail "submit (kill)"
await_hold "$(job_dir pv-p0-r5 kill)" start "$PID_kill"
client campaign status pv --json >"$TMP/before.json" || fail "campaign status before the kill"
kill -KILL "$PID_kill"
wait "$PID_kill" 2>/dev/null
start_daemon kill --workers 2
await "the resumed search done" campaign_done pv
client campaign status pv --json >"$TMP/after.json" || fail "campaign status after the restart"
runs_table "$TMP/after.json" >"$TMP/after.txt"
cmp -s "$TMP/ref.txt" "$TMP/after.txt" || {
    diff "$TMP/ref.txt" "$TMP/after.txt" >&2
    fail "the resumed search made other runs than the uninterrupted one"
}
grep -q "campaign=pv: slot pv-p0-r1 chosen again at setup.relative_velocity" "$TMP/kill.log" ||
    fail "the restarted daemon did not replan onto the runs it had"
python3 - "$TMP/ref.json" "$TMP/after.json" <<'PY' || fail "the groups differ after the restart"
import json, sys
a, b = (json.load(open(p))["groups"] for p in sys.argv[1:])
assert a == b, (a, b)
PY
stop_daemon kill
note "SIGKILL with $(json "$TMP/before.json" 'len(r["runs"])') runs chosen: the same $(wc -l <"$TMP/after.txt") runs"

# ---- cancel
DUSTDEM_HOLD=pv-p0-r1/start start_daemon can --workers 1
client campaign submit "$TMP/pv.json" >/dev/null 2>&1 || fail "submit (cancel)"
await_hold "$(job_dir pv-p0-r1 can)" start "$PID_can"
client campaign cancel pv >/dev/null 2>"$TMP/cancel.err" || fail "cancel: $(cat "$TMP/cancel.err")"
[ "$(campaign_state pv)" = cancelled ] || fail "not cancelled: $(cat "$TMP/cs-pv.json")"
cancel_settled() {
    client campaign status pv --json >"$TMP/cs.json" 2>/dev/null &&
        [ "$(json "$TMP/cs.json" 'all(x["state"] == "cancelled" for x in r["runs"])')" = True ]
}
await "every run of the cancelled search cancelled" cancel_settled
[ "$(json "$TMP/cs.json" 'sorted(x["job"] for x in r["runs"])')" = "['pv-p0-r1', 'pv-p0-r2', 'pv-p1-r1', 'pv-p1-r2']" ] ||
    fail "a cancelled search made jobs: $(cat "$TMP/cs.json")"
[ ! -d "$TMP/can/jobs/pv-p0-r3" ] || fail "a job folder after the cancel"
stop_daemon can

# ---- one run cancelled on its own: a run without an outcome, the search goes on to done
DUSTDEM_HOLD=pv-p0-r1/start start_daemon one --workers 2
client campaign submit "$TMP/pv.json" >/dev/null 2>&1 || fail "submit (one cancelled)"
await_hold "$(job_dir pv-p0-r1 one)" start "$PID_one"
client cancel pv-p0-r1 >/dev/null 2>"$TMP/cancel1.err" || fail "cancel pv-p0-r1: $(cat "$TMP/cancel1.err")"
await "the search with a cancelled run done" campaign_done pv
python3 - "$TMP/cs-pv.json" <<'PY' || fail "a cancelled run of a search: $(cat "$TMP/cs-pv.json")"
import json, sys
r = json.load(open(sys.argv[1]))
runs = {x["job"]: x for x in r["runs"]}
assert runs["pv-p0-r1"]["state"] == "cancelled", runs["pv-p0-r1"]
g = r["groups"][0]
assert g["done"] and g["finished"] == g["runs"] and g["successes"] + g["failures"] == g["runs"] - 1, g
assert "pv-p0-r3" in runs, runs  # chosen after the cancel: the search went on
PY
stop_daemon one

# ---- bad search blocks, refused through the client naming the field
start_daemon bad
bad() { # NAME SEARCH-BLOCK [VARY] EXPECTED-MESSAGE
    cat >"$TMP/$1.json" <<J
{ "name": "$1", "scene": { "setup": { "kind": "pair" } }, "vary": { $3 },
  "search": { $2 } }
J
    rc=0
    client campaign submit "$TMP/$1.json" >/dev/null 2>"$TMP/$1.err" || rc=$?
    [ $rc -eq 2 ] || fail "$1: exit $rc: $(cat "$TMP/$1.err")"
    grep -qF "$4" "$TMP/$1.err" || fail "$1: $(cat "$TMP/$1.err") (wanted: $4)"
}
OK='"key": "setup.relative_velocity", "range": [0.05, 20], "precision": 0.5'
bad unknown "$OK, \"budget\": 4, \"colour\": 1" '' "campaign.search: unknown key 'colour'"
bad nonnumeric '"key": "setup.kind", "range": [0, 1], "budget": 4, "precision": 0.1' '' \
    "campaign.search.key: 'setup.kind' is not a real-valued key"
bad outside '"key": "setup.relative_velocity", "range": [1, 20000], "budget": 4, "precision": 1' '' \
    "campaign.search.range: [1, 20000] is outside the limits of setup.relative_velocity"
bad budget0 "$OK, \"budget\": 0" '' "campaign.search.budget: must be an integer in [1, 1000], got 0"
bad alsovaried "$OK, \"budget\": 4" '"setup.relative_velocity": [1, 2]' \
    "campaign.search.key: 'setup.relative_velocity' is also varied"
[ -z "$(ls "$TMP/bad/jobs")" ] && [ -z "$(ls "$TMP/bad/campaigns")" ] || fail "a refused search left files"
stop_daemon bad
note ok
