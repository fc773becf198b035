# daemon.sh -- a campaign through a real daemon, against the same campaign
# run without one.
#   - reference: dustdemd campaign expand + dustdemd run of every scene +
#     dustdemd campaign report;
#   - campaign submit prints the id alone on the first line; the same file
#     again answers the same campaign and makes no new job; another file
#     under the name is refused (conflict) and changes nothing; a campaign
#     beyond max-queued is refused with nothing created; a bad file is
#     refused by the client with the field named;
#   - the jobs are ordinary jobs (dustdem list); they start round by round,
#     the cheapest point first (the order of the daemon's log);
#   - SIGKILL of the daemon mid-campaign (the first round done, two runs held
#     at step 100 by DUSTDEM_HOLD, two queued),
#     restart on the same state directory: the campaign completes, and the
#     report through the client has runs.csv equal to the reference but for
#     wall times; check_report.py recomputes its numbers; campaign status
#     per group agrees with the results; its cost model, ETA and predicted
#     run times are recomputed from the status's own runs;
#   - disk: every finished job keeps its final state and no checkpoint
#     (default --keep-finished snapshot); `checkpoint` keeps only the final
#     checkpoint, `all` both and the intermediate ones;
#   - cancel: a second campaign cancelled at once ends with no job queued or
#     running; cancel again succeeds; cancelling an ended campaign is a
#     conflict.
. "$(dirname "$0")/lib.sh"

# ---- the reference, without a daemon
"$DUSTDEMD" campaign expand "$HERE/small.json" --out "$TMP/exp" >/dev/null 2>&1 || fail "expand"
run_expanded "$TMP/exp"
"$DUSTDEMD" campaign report "$TMP/exp" --out "$TMP/ref" >/dev/null 2>&1 || fail "reference report"

# ---- refusals that change nothing
start_daemon q --max-queued 5
rc=0
client campaign submit "$HERE/small.json" >"$TMP/q.out" 2>"$TMP/q.err" || rc=$?
[ $rc -eq 3 ] || fail "a campaign beyond max-queued: exit $rc"
grep -q "more than max-queued 5" "$TMP/q.err" || fail "max-queued message: $(cat "$TMP/q.err")"
[ -z "$(ls "$TMP/q/jobs")" ] && [ -z "$(ls "$TMP/q/campaigns")" ] || fail "a refused campaign left files"
printf '{"name": "bad", "scene": {"setup": {"kind": "collision"}}, "vary": {"setup.aggregate.radius": [5]}}' >"$TMP/bad.json"
rc=0
client campaign submit "$TMP/bad.json" >/dev/null 2>"$TMP/bad.err" || rc=$?
[ $rc -eq 2 ] || fail "a bad campaign file: exit $rc"
grep -q "campaign.vary: 'setup.aggregate.radius' is not a scene key" "$TMP/bad.err" || fail "bad file: $(cat "$TMP/bad.err")"
stop_daemon q

# ---- submit, idempotence, conflict
HOLD2=small-p0-r2/step:100,small-p1-r2/step:100,small-p2-r2/step:100,small-p3-r2/step:100
DUSTDEM_HOLD=$HOLD2 start_daemon s --workers 2 --checkpoint-every 0.2
client campaign submit "$HERE/small.json" >"$TMP/sub.out" 2>"$TMP/sub.err" || fail "submit: $(cat "$TMP/sub.err")"
[ "$(head -n 1 "$TMP/sub.out")" = small ] || fail "submit's first line is '$(head -n 1 "$TMP/sub.out")'"
client campaign submit "$HERE/small.json" >"$TMP/sub2.out" 2>"$TMP/sub2.err" || fail "second submit"
[ "$(head -n 1 "$TMP/sub2.out")" = small ] || fail "second submit: $(cat "$TMP/sub2.out")"
grep -q "already known" "$TMP/sub2.err" || fail "second submit: $(cat "$TMP/sub2.err")"
sed 's/"runs": 2/"runs": 3/' "$HERE/small.json" >"$TMP/other.json"
rc=0
client campaign submit "$TMP/other.json" >/dev/null 2>"$TMP/other.err" || rc=$?
[ $rc -eq 3 ] || fail "another file under the same name: exit $rc"
grep -q "conflict: campaign 'small' exists with another definition" "$TMP/other.err" || fail "$(cat "$TMP/other.err")"
client list --name small --json >"$TMP/list.json" || fail "list"
[ "$(json "$TMP/list.json" 'len(r["jobs"])')" = 8 ] || fail "the campaign has $(json "$TMP/list.json" 'len(r["jobs"])') jobs, not 8"
[ "$(ls "$TMP/s/campaigns")" = small ] || fail "campaign folders: $(ls "$TMP/s/campaigns")"

# ---- SIGKILL mid-campaign: some done, one running.  The daemon holds every
# job of the second round at step 100 (DUSTDEM_HOLD): the first round's four
# end, two of the second start and are held, the last two stay queued -- the
# moment of the kill is that one on any machine.
second_round_held() {
    [ "$(ls "$TMP"/s/jobs/small-p*-r2/hold.step-100 2>/dev/null | wc -l)" -eq 2 ]
}
await "two jobs of the second round held at step 100" second_round_held
client campaign status small --json >"$TMP/cs.json" 2>/dev/null || fail "campaign status"
[ "$(json "$TMP/cs.json" '[sum(x["state"] == s for x in r["runs"]) for s in ("done", "running", "queued")]')" = "[4, 2, 2]" ] ||
    fail "held: not 4 done, 2 running, 2 queued: $(json "$TMP/cs.json" '[(x["job"], x["state"]) for x in r["runs"]]')"
kill -KILL "$PID_s"
wait "$PID_s" 2>/dev/null
note "killed with $(json "$TMP/cs.json" 'sum(x["state"] == "done" for x in r["runs"])') of 8 runs done"
# the start order so far: round by round, the cheapest point first
python3 - "$TMP/s.log" "$TMP/cs.json" <<'PY' || fail "jobs did not start round by round, cheapest first"
import json, re, sys
r = json.load(open(sys.argv[2]))
want = [x["job"] for x in sorted(r["runs"], key=lambda x: (x["run"], x["n_particles"] * x["max_steps"], x["point"]))]
got = re.findall(r"job=(small-p\d+-r\d+) running \(", open(sys.argv[1]).read())
if got != want[:len(got)] or len(got) < 3:
    sys.exit("started %s, expected the order %s" % (got, want))
PY
# the cost model of that status, recomputed: k = sum(wall) / sum(N x steps) over the done jobs (the
# only ones on this server), steps of the others predicted as max_steps x the mean steps/max_steps of
# the done ones, ETA = max(work left / workers, the longest run left)
python3 - "$TMP/cs.json" <<'PY' || fail "the cost model of campaign status is not the documented one"
import json, sys
r = json.load(open(sys.argv[1]))
done = [x for x in r["runs"] if x["state"] == "done"]
k = sum(x["wall_seconds"] for x in done) / sum(x["n_particles"] * x["step"] for x in done)
f = sum(x["step"] / x["max_steps"] for x in done) / len(done)
close = lambda a, b: abs(a - b) <= 1e-9 * abs(b)
assert r["calibrated_on"] == len(done) and close(r["cost_per_particle_step"], k), (r["cost_per_particle_step"], k)
left = [k * x["n_particles"] * max(f * x["max_steps"] - x["step"], 0) for x in r["runs"]
        if x["state"] in ("queued", "running")]
assert close(r["remaining_s"], sum(left)), (r["remaining_s"], sum(left))
assert close(r["eta_s"], max(sum(left) / r["workers"], max(left))), (r["eta_s"], left)
for x in r["runs"]:
    assert close(x["predicted_s"], k * x["n_particles"] * f * x["max_steps"]), x
PY
start_daemon s --workers 2 --checkpoint-every 0.2
t0=$(date +%s)
while :; do
    client campaign status small --json >"$TMP/cs.json" 2>/dev/null &&
        [ "$(json "$TMP/cs.json" 'r["state"]')" = done ] && break
    [ $(($(date +%s) - t0)) -lt 300 ] || fail "the campaign did not finish after the restart"
    sleep 0.2
done
[ "$(json "$TMP/cs.json" 'all(x["state"] == "done" for x in r["runs"])')" = True ] || fail "not every run is done"
[ "$(json "$TMP/cs.json" 'r["calibrated_on"] == 8 and r["cost_per_particle_step"] > 0 and r["eta_s"] == 0')" = True ] ||
    fail "cost model: $(json "$TMP/cs.json" '(r["calibrated_on"], r["cost_per_particle_step"], r["eta_s"])')"

# ---- the report through the client equals the reference
client campaign report small --out "$TMP/rep" >"$TMP/rep.out" 2>&1 || fail "campaign report: $(cat "$TMP/rep.out")"
same_runs_csv "$TMP/rep/runs.csv" "$TMP/ref/runs.csv"
args=""
for d in "$TMP"/s/jobs/small-*; do args="$args $(basename "$d")=$d/result.json"; done
# shellcheck disable=SC2086
python3 "$HERE/check_report.py" "$TMP/rep" --results $args || fail "daemon report"
dirs=""
for d in "$TMP"/s/jobs/small-*; do dirs="$dirs $(basename "$d")=$d"; done
# shellcheck disable=SC2086
python3 "$HERE/check_watch.py" "$TMP/rep" --dirs $dirs >/dev/null || fail "daemon report: the diagnostics columns"
# status per group: f_gro,mean so far of the finished runs, as printed
client campaign status small >"$TMP/status.txt" || fail "campaign status"
python3 - "$TMP/status.txt" "$TMP/cs.json" <<'PY' || fail "campaign status: $(cat "$TMP/status.txt")"
import json, math, re, statistics, sys
text = open(sys.argv[1]).read()
r = json.load(open(sys.argv[2]))
assert "8 runs: 8 done, 0 running, 0 queued, 0 failed, 0 cancelled" in text, text
for g in ("6", "7"):
    f = [x["f_gro"] for x in r["runs"] if x["job"] in [y["job"] for y in r["runs"]]
         and (x["point"] < 2) == (g == "6")]
    line = "%.3f +- %.3f (4)" % (statistics.fmean(f), statistics.stdev(f) / math.sqrt(4))
    assert re.search(r"^%s +4 +4 +0 +0 +0 +0 +%s$" % (g, re.escape(line)), text, re.M), (g, line)
PY

# ---- disk: the final state, no checkpoints
python3 - "$TMP"/s/jobs/small-* <<'PY' || fail "the finished jobs do not keep exactly their final state"
import glob, json, os, sys
for d in sys.argv[1:]:
    steps = json.load(open(os.path.join(d, "result.json")))["steps"]
    snaps = glob.glob(os.path.join(d, "snapshots", "snapshot-*.h5"))
    assert os.path.getsize(os.path.join(d, "snapshots.xmf")) > 0, d + ": no snapshots.xmf"
    assert snaps == [os.path.join(d, "snapshots", "snapshot-%012d.h5" % steps)], (d, snaps, steps)
    assert not glob.glob(os.path.join(d, "checkpoint-*.h5")), d + " keeps checkpoints"
PY

# ---- cancel
sed 's/"name": "small"/"name": "tiny2"/' "$HERE/small.json" >"$TMP/tiny2.json"
client campaign submit "$TMP/tiny2.json" >/dev/null 2>&1 || fail "submit tiny2"
client campaign cancel tiny2 >"$TMP/cancel.out" || fail "cancel"
grep -q "^tiny2 cancelled" "$TMP/cancel.out" || fail "cancel: $(cat "$TMP/cancel.out")"
client campaign cancel tiny2 >/dev/null || fail "cancel again"
client campaign status tiny2 --json >"$TMP/c2.json" || fail "status tiny2"
[ "$(json "$TMP/c2.json" 'r["state"] == "cancelled" and not any(x["state"] in ("queued", "running") for x in r["runs"])')" = True ] ||
    fail "a cancelled campaign still has work"
rc=0
client campaign cancel small >/dev/null 2>"$TMP/c3.err" || rc=$?
[ $rc -eq 3 ] && grep -q "has already ended" "$TMP/c3.err" || fail "cancel of an ended campaign: exit $rc $(cat "$TMP/c3.err")"
client campaign list >"$TMP/clist.txt" || fail "campaign list"
grep -q "^tiny2 *cancelled" "$TMP/clist.txt" && grep -q "^small *done *8 *8" "$TMP/clist.txt" || fail "list: $(cat "$TMP/clist.txt")"
stop_daemon s

# ---- the other disk policies, on one job each: a checkpoint every 5,000 of
# its 19,053 steps (the scene's checkpoint.every_steps, not wall seconds)
cat >"$TMP/one.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5, "seed": 3,
             "aggregate": { "radius_over_r1": 5, "filling_factor": 0.4 } },
  "checkpoint": { "every_steps": 5000 } }
J
for policy in checkpoint all; do
    start_daemon "p$policy" --keep-finished "$policy"
    id=$(client submit "$TMP/one.json" --id "one-$policy" 2>/dev/null | head -n 1)
    wait_for "$id" 'j["state"] == "done"' 300
    d="$TMP/p$policy/jobs/$id"
    steps=$(json "$d/result.json" 'r["steps"]')
    final="checkpoint-$(printf %012d "$steps").h5"
    [ -f "$d/$final" ] || fail "$policy: no final checkpoint $final"
    n=$(ls "$d"/checkpoint-*.h5 | wc -l)
    if [ "$policy" = checkpoint ]; then
        [ "$n" -eq 1 ] || fail "checkpoint: $n checkpoints kept"
        [ ! -e "$d/snapshots.xmf" ] || fail "checkpoint: a snapshot"
    else
        [ "$steps" -gt 15000 ] || fail "all: the job ran $steps steps, fewer than the 3 checkpoints every 5000 steps"
        [ "$n" -ge 2 ] || fail "all: $n checkpoints kept"
        ls "$d" | grep -Eq '^checkpoint-0000000[01][05]000\.h5$' || fail "all: no checkpoint of a multiple of 5000: $(ls "$d")"
        [ -s "$d/snapshots.xmf" ] || fail "all: no snapshot"
    fi
    stop_daemon "p$policy"
done
note ok
