# progress.sh -- DIR/progress.json, the run's report on itself
# (daemon/state/progress_file.h): rewritten while the run goes (step grows,
# the rate becomes known), "stopped" with exit 4 and the stop message after
# SIGUSR1, resumed_step after a resume; "done" with exit 0 and the outcome;
# a simulation that fails (a pair at 10 km/s: a contact jumps past breaking
# within one step) ends "failed" with exit 3 and the engine's message; a
# scene the engine refuses (a step beyond the stability limit) in a batch
# folder (--resume-or-start) ends "failed" with exit 2 and the reason,
# while the same refusal without --resume-or-start writes nothing.  The
# Slurm job id and restart count are recorded (digits only).
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json" 5e-6 # runs about 7 s on an idle machine: still running when looked at
d="$TMP/run"
SLURM_JOB_ID=77 SLURM_RESTART_COUNT=2 "$DUSTDEMD" run "$TMP/s.json" --out "$d" --progress-every 0.2 --quiet \
    > /dev/null 2> "$TMP/run.stderr" &
pid=$!
i=0
while [ ! -f "$d/progress.json" ] && [ $i -lt 200 ]; do
    sleep 0.05
    i=$((i + 1))
done
sleep 1
s1=$(json_get "$d/progress.json" 'r["step"]')
[ "$(json_get "$d/progress.json" 'r["state"]')" = running ] || fail "not running: $(cat "$d/progress.json")"
[ "$(json_get "$d/progress.json" 'r["exit_status"]')" = None ] || fail "exit_status while running"
[ "$(json_get "$d/progress.json" 'r["steps_per_s"] is not None and r["steps_per_s"] > 0')" = True ] ||
    fail "no rate after 1 s: $(cat "$d/progress.json")"
[ "$(json_get "$d/progress.json" 'r["slurm_job_id"], r["slurm_restarts"], r["pid"]')" = "('77', 2, $pid)" ] ||
    fail "Slurm variables or pid: $(cat "$d/progress.json")"
sleep 0.6
s2=$(json_get "$d/progress.json" 'r["step"]')
[ "$s2" -gt "$s1" ] || fail "progress.json not rewritten: step $s1 then $s2"
kill -USR1 "$pid"
rc=0
wait "$pid" || rc=$?
[ "$rc" -eq 4 ] || fail "SIGUSR1: exit $rc"
step=$(sed -n 's/.*stopped at step \([0-9]*\) (SIGUSR1).*/\1/p' "$TMP/run.stderr")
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
