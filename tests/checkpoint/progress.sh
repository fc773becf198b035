# progress.sh -- DIR/progress.json, the run's report on itself
# (daemon/state/progress_file.h): rewritten while the run goes (step grows,
# the rate becomes known), "stopped" with exit 4 and the stop message after
# SIGUSR1, resumed_step after a resume; "done" with exit 0 and the outcome;
# a simulation that fails (a pair at 10 km/s: a contact jumps past breaking
# within one step) ends "failed" with exit 3 and the engine's message; a
# scene the engine refuses (a step beyond the stability limit) in a batch
# folder (--resume-or-start) ends "failed" with exit 2 and the reason,
# while the same refusal without --resume-or-start writes nothing.  The
# Slurm job id and restart count are recorded (digits only).  The stopping
# rule's keys (decidable_step, decidable_time, eta_decidable_s): null for a
# run that does not stop once decided; ahead and passed for one that does,
# as its progress line says.
. "$(dirname "$0")/lib.sh"

# The run is held at step 2000 (DUSTDEM_HOLD), kept there a little over the
# rate's shortest window (0.5 s: so the rate is known from the next sample
# on), released, and held again at step 4000, where it is stopped: every
# number read is the one of a known step, on any machine.
write_scene "$TMP/s.json" 1e-7 # 7310 steps
d="$TMP/run"
DUSTDEM_HOLD=step:2000,step:4000 SLURM_JOB_ID=77 SLURM_RESTART_COUNT=2 "$DUSTDEMD" run "$TMP/s.json" --out "$d" \
    --progress-every 0.2 --quiet > /dev/null 2> "$TMP/run.stderr" &
pid=$!
await_hold "$d" step:2000 "$pid"
[ "$(json_get "$d/progress.json" 'r["state"], r["step"], r["exit_status"]')" = "('running', 2000, None)" ] ||
    fail "held at step 2000: $(cat "$d/progress.json")"
[ "$(json_get "$d/progress.json" 'r["slurm_job_id"], r["slurm_restarts"], r["pid"]')" = "('77', 2, $pid)" ] ||
    fail "Slurm variables or pid: $(cat "$d/progress.json")"
sleep 0.6 # held: the run cannot move meanwhile
release "$d" step:2000
await_hold "$d" step:4000 "$pid"
[ "$(json_get "$d/progress.json" 'r["state"], r["step"]')" = "('running', 4000)" ] ||
    fail "progress.json not rewritten at step 4000: $(cat "$d/progress.json")"
[ "$(json_get "$d/progress.json" 'r["steps_per_s"] is not None and r["steps_per_s"] > 0')" = True ] ||
    fail "no rate after a sample window of 0.6 s: $(cat "$d/progress.json")"
kill -USR1 "$pid"
rc=0
wait "$pid" || rc=$?
[ "$rc" -eq 4 ] || fail "SIGUSR1: exit $rc"
step=$(sed -n 's/.*stopped at step \([0-9]*\) (SIGUSR1).*/\1/p' "$TMP/run.stderr")
[ "$step" = 4000 ] || fail "SIGUSR1 while held at step 4000: stopped at step '$step'"
[ "$(json_get "$d/progress.json" 'r["state"], r["exit_status"], r["step"], r["checkpoint_step"]')" = \
    "('stopped', 4, $step, $step)" ] || fail "after SIGUSR1: $(cat "$d/progress.json")"
json_get "$d/progress.json" 'r["message"]' | grep -q "^stopped at step $step (SIGUSR1)" ||
    fail "stop message: $(cat "$d/progress.json")"

expect_rc 4 "resume" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --resume-or-start --stop-at-step $((step + 100)) --quiet
[ "$(json_get "$d/progress.json" 'r["state"], r["resumed_step"], r["step"], r["slurm_job_id"]')" = \
    "('stopped', $step, $((step + 100)), None)" ] || fail "after the resume: $(cat "$d/progress.json")"

write_scene "$TMP/short.json" 2e-8
expect_rc 0 "short run" env SLURM_JOB_ID='1;touch x' "$DUSTDEMD" run "$TMP/short.json" --out "$TMP/short" --quiet
steps=$(json_get "$TMP/short/result.json" 'r["steps"]')
[ "$(json_get "$TMP/short/progress.json" 'r["state"], r["exit_status"], r["step"], r["checkpoint_step"], r["resumed_step"], r["slurm_job_id"]')" = \
    "('done', 0, $steps, $steps, None, None)" ] || fail "done: $(cat "$TMP/short/progress.json")"
json_get "$TMP/short/progress.json" 'r["message"]' | grep -q "^[a-z]*: N_lar [0-9]* of 274, f_gro .*, $steps steps$" ||
    fail "done message: $(cat "$TMP/short/progress.json")"

# the stopping rule's ETA: a run that stops once decided reports the
# earliest decidable step (the first check at or after stop.min_time) and
# the wall time to it while it lies ahead, null once it is passed (the rule
# is checking); its progress line says the same.  quiet_window 1 s keeps
# both runs undecided, and max_time 1e-3 s (73 million steps: hours) keeps
# them running until the test stops them, however fast the machine.
rule_scene() { # FILE MIN_TIME [WHEN_DECIDED]
    cat > "$1" <<J
{ "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 7, "filling_factor": 0.4 } },
  "time_step": 0.05,
  "stop": { "max_time": 1e-3, "when_decided": ${3:-true}, "min_time": $2, "quiet_window": 1 } }
J
}
# runs DIR in the background until progress.json has a rate and stderr a
# progress line, then stops it (SIGUSR1, exit 4)
rule_run_seen() { # DIR
    [ -f "$1/progress.json" ] && grep -q "^step " "$1.stderr" &&
        [ "$(json_get "$1/progress.json" 'r["steps_per_s"] is not None')" = True ]
}
watch_rule_run() { # SCENE DIR
    "$DUSTDEMD" run "$1" --out "$2" --progress-every 0.2 > /dev/null 2> "$2.stderr" &
    _pid=$!
    await "$2: a rate in progress.json and a progress line" rule_run_seen "$2"
    cp "$2/progress.json" "$2.running.json"
    kill -USR1 "$_pid"
    _rc=0
    wait "$_pid" || _rc=$?
    [ "$_rc" -eq 4 ] || fail "$2: SIGUSR1: exit $_rc"
}
[ "$(json_get "$d/progress.json" '[k in r and r[k] is None for k in ("decidable_step", "decidable_time", "eta_decidable_s")]')" = \
    "[True, True, True]" ] || fail "when_decided false: the decidable keys are not all null: $(cat "$d/progress.json")"
rule_scene "$TMP/ahead.json" 4.5e-4
watch_rule_run "$TMP/ahead.json" "$TMP/ahead"
python3 - "$TMP/ahead.running.json" << 'P' || fail "decidable ahead: $(cat "$TMP/ahead.running.json")"
import json, math, sys
r = json.load(open(sys.argv[1]))
ds, dt, eta = r["decidable_step"], r["decidable_time"], r["eta_decidable_s"]
assert r["state"] == "running" and r["step"] < ds < r["max_steps"], r
dt_step = 1e-3 / r["max_steps"]  # max_time / max_steps: dt to within one step
assert 4.5e-4 <= dt and abs(dt - ds * dt_step) <= 2 * dt_step, (dt, ds, dt_step)
# the rate's ETA: (decidable_step - step) / steps_per_s, within the rounding of the record's moment
want = (ds - r["step"]) / r["steps_per_s"]
assert eta > 0 and abs(eta - want) <= 1e-9 * want + 1e-6, (eta, want)
assert r["eta_s"] > eta, (r["eta_s"], eta)
P
grep "^step " "$TMP/ahead.stderr" | tail -n 1 | grep -q "decidable from t 0.00045[0-9]* s (ETA [^)]*), at the latest ETA" ||
    fail "progress line, decidable ahead: $(grep "^step " "$TMP/ahead.stderr" | tail -n 1)"
rule_scene "$TMP/past.json" 1e-9
watch_rule_run "$TMP/past.json" "$TMP/past"
[ "$(json_get "$TMP/past.running.json" 'r["state"] == "running" and 0 < r["decidable_step"] < r["step"] and r["eta_decidable_s"] is None and r["eta_s"] is not None')" = True ] ||
    fail "decidable passed: $(cat "$TMP/past.running.json")"
grep "^step " "$TMP/past.stderr" | tail -n 1 | grep -q "rule checking since t [0-9.e-]* s, at the latest ETA" ||
    fail "progress line, decidable passed: $(grep "^step " "$TMP/past.stderr" | tail -n 1)"
rule_scene "$TMP/full.json" 1e-9 false
watch_rule_run "$TMP/full.json" "$TMP/full"
[ "$(json_get "$TMP/full.running.json" '[r[k] for k in ("decidable_step", "decidable_time", "eta_decidable_s")] == [None] * 3 and r["eta_s"] is not None')" = True ] ||
    fail "when_decided false, running: $(cat "$TMP/full.running.json")"
line=$(grep "^step " "$TMP/full.stderr" | tail -n 1)
case "$line" in
    *decidable* | *"rule checking"*) fail "a when_decided false run talks about deciding early: $line" ;;
    *" ETA "*) ;;
    *) fail "progress line of a when_decided false run without its ETA: $line" ;;
esac

# a simulation that fails for real
cat > "$TMP/fast.json" << 'J'
{ "setup": { "kind": "pair", "relative_velocity": 1e4 }, "time_step": 0.05 }
J
expect_rc 3 "10 km/s pair" "$DUSTDEMD" run "$TMP/fast.json" --out "$TMP/fast" --quiet
[ "$(json_get "$TMP/fast/progress.json" 'r["state"], r["exit_status"]')" = "('failed', 3)" ] ||
    fail "failed run: $(cat "$TMP/fast/progress.json")"
json_get "$TMP/fast/progress.json" 'r["message"]' | grep -q "^simulation failed at step [0-9]*" ||
    fail "failure message: $(cat "$TMP/fast/progress.json")"
[ ! -e "$TMP/fast/result.json" ] || fail "a failed run wrote result.json"

# a refused scene: reported in a batch folder, silent otherwise
sed 's/"time_step": 0.05/"time_step": 0.9/' "$TMP/s.json" > "$TMP/unstable.json"
mkdir "$TMP/bad" "$TMP/bad2"
expect_rc 2 "unstable scene, plain" "$DUSTDEMD" run "$TMP/unstable.json" --out "$TMP/bad2" --quiet
[ ! -e "$TMP/bad2/progress.json" ] || fail "a plain refused run wrote progress.json"
expect_rc 2 "unstable scene, batch" "$DUSTDEMD" run "$TMP/unstable.json" --out "$TMP/bad" --resume-or-start --quiet
[ "$(json_get "$TMP/bad/progress.json" 'r["state"], r["exit_status"], r["step"]')" = "('failed', 2, None)" ] ||
    fail "refused batch run: $(cat "$TMP/bad/progress.json")"
json_get "$TMP/bad/progress.json" 'r["message"]' | grep -q "scene refused (.*stability" ||
    fail "refusal message: $(cat "$TMP/bad/progress.json")"
note ok
