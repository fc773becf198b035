# failure.sh -- jobs that fail for real end failed with the run's own
# message and are never requeued or submitted again:
#   f-bad   bad input the server cannot see: its folder holds a checkpoint
#           of another scene when the Slurm job starts (put there while
#           the partition is DOWN, so Slurm queues the job and starts nothing;
#           set UP by the test once the file is in place; the server's
#           --slurm-sbatch-args refuses --hold): `dustdemd run --resume-or-start` refuses to mix
#           them, exit 2
#   f-sim   a simulation that fails (a pair at 10 km/s: a contact moves
#           past breaking within one step), exit 3
# Their Slurm jobs end FAILED with that exit code, restart count 0, one
# submission each.  A job that cannot run at all (dustdemd missing on the
# nodes: the script ends before any run writes progress.json) is submitted
# again --slurm-retries times -- its Slurm jobs made no progress -- and then
# fails, saying that nothing came from the run.
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/bad.json" 4
tiny_scene "$TMP/other.json" 4
sed -i 's/"seed": 3/"seed": 4/' "$TMP/other.json"
"$DUSTDEMD" run "$TMP/other.json" --out "$TMP/other" --stop-at-step 100 --quiet > /dev/null 2>&1
[ -f "$TMP/other/checkpoint-000000000100.h5" ] || fail "no checkpoint of the other scene"
cat > "$TMP/fast.json" << 'J'
{ "setup": { "kind": "pair", "relative_velocity": 1e4 }, "time_step": 0.05 }
J
scontrol update PartitionName=debug State=DOWN || fail "partition debug DOWN"
start_slurm_daemon s --slurm-retries 1

# has_sid ID: the server has recorded the Slurm job id of ID
has_sid() {
    sid "$1" 2> /dev/null | grep -Eq '^[0-9]+$'
}
t0=$(t_now)
client submit "$TMP/bad.json" --id f-bad > /dev/null 2>&1 || fail "submit f-bad"
cp "$TMP/other/checkpoint-000000000100.h5" "$TMP/s/jobs/f-bad/"
client submit "$TMP/fast.json" --id f-sim > /dev/null 2>&1 || fail "submit f-sim"
for id in f-bad f-sim; do
    wait_until "$id submitted to Slurm" 300 has_sid "$id"
done
scontrol update PartitionName=debug State=UP || fail "partition debug UP"
wait_for f-bad 'j["state"] == "failed"' 300
wait_for f-sim 'j["state"] == "failed"' 300
t_fail=$(since "$t0")
client status f-bad --json > "$TMP/bad.st" || fail "status f-bad"
json "$TMP/bad.st" 'r["jobs"][0]["message"]' | grep -q "holds checkpoints of another scene .*(dustdemd run exit 2 in Slurm job" ||
    fail "f-bad message: $(json "$TMP/bad.st" 'r["jobs"][0]["message"]')"
client status f-sim --json > "$TMP/sim.st" || fail "status f-sim"
json "$TMP/sim.st" 'r["jobs"][0]["message"]' | grep -q "simulation failed at step [0-9]* .*(dustdemd run exit 3 in Slurm job" ||
    fail "f-sim message: $(json "$TMP/sim.st" 'r["jobs"][0]["message"]')"
client result f-sim > /dev/null 2>&1
[ $? -eq 5 ] || fail "result of a failed job: not exit 5"
# no requeue can follow: the server judged both failed (and submits nothing more), and a
# job script decides its requeue before its job ends, so a FAILED Slurm job stays FAILED
for id in f-bad f-sim; do
    s=$(sid "$id")
    want=2
    [ "$id" = f-sim ] && want=3
    wait_until "$id: Slurm job $s FAILED" 300 sh -c "scontrol -o show job $s > '$TMP/show.txt'; grep -q 'JobState=FAILED' '$TMP/show.txt'"
    grep -q "JobState=FAILED .*Restarts=0 .*ExitCode=$want:0" "$TMP/show.txt" ||
        fail "$id: Slurm job $s: $(tr ' ' '\n' < "$TMP/show.txt" | grep -E '^(JobState|Restarts|ExitCode)=')"
    [ "$(slurm_jobs_of "$id")" -eq 1 ] || fail "$id has $(slurm_jobs_of "$id") Slurm jobs"
    [ "$(json "$TMP/s/jobs/$id/slurm.json" 'r["attempt"]')" = 1 ] || fail "$id was submitted again"
done
measured "bad input (exit 2) and a failing simulation (exit 3): both failed with the run's message, Slurm FAILED, Restarts=0, one submission each; $t_fail s from submit to both failed"
stop_daemon s

# -- cannot run at all: retried, then failed
start_slurm_daemon t --slurm-retries 1 --slurm-dustdemd /nonexistent/dustdemd
t0=$(t_now)
client submit "$TMP/fast.json" --id f-none > /dev/null 2>&1 || fail "submit f-none"
wait_for f-none 'j["state"] == "failed"' 300
client status f-none --json > "$TMP/none.st" || fail "status f-none"
msg=$(json "$TMP/none.st" 'r["jobs"][0]["message"]')
echo "$msg" | grep -q "ended FAILED (exit 2:0).*2 submissions in a row made no progress (slurm-retries 1).*nothing from the run" ||
    fail "f-none message: $msg"
[ "$(json "$TMP/t/jobs/f-none/slurm.json" 'r["attempt"]')" = 2 ] || fail "f-none: not exactly 2 submissions"
grep -q "is not an executable on" "$TMP/t/jobs/f-none/slurm.out" || fail "slurm.out does not say why"
measured "dustdemd missing on the node: 2 Slurm jobs (slurm-retries 1), then failed $(since "$t0") s after submit"
stop_daemon t
note ok
