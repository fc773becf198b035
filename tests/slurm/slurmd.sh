# slurmd.sh -- the node's slurmd killed with SIGKILL, and the job's own
# slurmstepd killed with SIGKILL (Slurm's sharp edges, where a copy of the
# run outlives what Slurm knows):
#   slurmd   the run goes on without it (held at step 20000 when slurmd is
#            killed, released, it reaches its next hold, step 40000, where it
#            stays: the scene need not outlast Slurm's timeouts); after
#            SlurmdTimeout the node is DOWN and the job requeued; when slurmd
#            starts again it kills the old copy, and the job runs again,
#            resuming from the newest checkpoint in its folder, step 40000.
#   stepd    the run is orphaned and goes on (held at step 20000) while
#            Slurm requeues the job: the new copy finds the folder locked and
#            waits (--wait-lock); the orphan, stopped with SIGTERM,
#            checkpoints at step 20000 and exits 4 without requeueing the job
#            (it is no longer the job's current incarnation); the new copy
#            takes the folder and resumes from the orphan's checkpoint.
# The holds are DUSTDEM_HOLD in the server's environment, which its Slurm
# jobs inherit (sbatch's default --export=ALL); a checkpoint every 10000
# steps (the scene's checkpoint.every_steps) puts one at each hold.
# Both end with the result of `dustdemd run` on this machine; one Slurm job
# each, never submitted twice by the server.
. "$(dirname "$0")/lib.sh"

# 146,000 steps; the runs are held while Slurm's timeouts pass
LONG_TIME=2e-6 LONG_EVERY=10000 LONG_HOLD=sd-1/step:20000,sd-1/step:40000,sd-2/step:20000 long_job

# -- slurmd SIGKILL
submit_held sd-1 step:20000
s1=$SID
old=$(progress sd-1 'r["pid"]')
t0=$(t_now)
kill -9 "$(cat "$CLUSTER/run/slurmd.pid")" || fail "kill slurmd"
release "$(jdir sd-1)" step:20000
await_hold "$(jdir sd-1)" step:40000 # it went on without slurmd
wait_until "node DOWN after slurmd died" 300 sh -c 'sinfo -h -o %T | grep -q "^down"'
t_down=$(since "$t0")
wait_until "sd-1 requeued" 300 sh -c "[ \"\$(squeue -h -j $s1 -o %T)\" = PENDING ]"
t_requeue=$(since "$t0")
kill -0 "$old" 2> /dev/null && alive=yes || alive=no
t1=$(t_now)
bash "$SRC/deploy/slurm/local-cluster.sh" start-slurmd "$CLUSTER" || fail "slurmd did not start again"
wait_until "the old copy killed" 300 sh -c "! kill -0 $old 2> /dev/null"
t_killed=$(since "$t1")
newest=$(ls "$TMP/s/jobs/sd-1"/checkpoint-*.h5 | sort | tail -n 1 | sed 's/.*checkpoint-0*\([0-9][0-9]*\)\.h5/\1/')
[ "$newest" = 40000 ] || fail "the newest checkpoint is of step $newest, not of the hold, 40000"
wait_run sd-1 'r["slurm_restarts"] >= 1 and r["state"] in ("running", "done")' 300
t_back=$(since "$t1")
[ "$(progress sd-1 'r["resumed_step"]')" = "$newest" ] ||
    fail "resumed from step $(progress sd-1 'r["resumed_step"]'), not the newest checkpoint $newest"
measured "slurmd SIGKILL: the run went on without slurmd; node DOWN after $t_down s, job requeued after $t_requeue s (old copy still there: $alive); slurmd restarted: old copy killed after $t_killed s, job running again after $t_back s, resumed from the newest checkpoint (step $newest)"
wait_for sd-1 'j["state"] == "done"' 300
long_ref_wait
client result sd-1 --json > "$TMP/result-a.json" || fail "result sd-1"
same_result "$TMP/result-a.json" "$TMP/ref/result.json"
[ "$(slurm_jobs_of sd-1)" -eq 1 ] || fail "sd-1 has $(slurm_jobs_of sd-1) Slurm jobs"
[ "$(json "$TMP/s/jobs/sd-1/slurm.json" 'r["attempt"]')" = 1 ] || fail "the server submitted sd-1 again"

# -- slurmstepd SIGKILL: an orphan and the lock
submit_held sd-2 step:20000
s2=$SID
orphan=$(progress sd-2 'r["pid"]')
stepd=$(ps -o ppid= -p "$(ps -o ppid= -p "$orphan" | tr -d ' ')" | tr -d ' ')
ps -o args= -p "$stepd" | grep -q "slurmstepd" || fail "no slurmstepd above the run (pid $stepd: $(ps -o args= -p "$stepd"))"
t0=$(t_now)
kill -9 "$stepd"
wait_until "slurmstepd exited" 300 exited "$stepd"
wait_until "sd-2 requeued after its slurmstepd died" 300 sh -c "[ \"\$(squeue -h -j $s2 -o %T)\" = PENDING ]"
t_requeue=$(since "$t0")
wait_until "the new copy waiting for the lock" 300 grep -q "in use by another dustdemd (pid $orphan .*waiting up to" \
    "$TMP/s/jobs/sd-2/slurm.out"
t_wait=$(since "$t0")
kill -0 "$orphan" || fail "the orphan is gone"
held "$(jdir sd-2)" step:20000 || fail "the orphan is no longer held at step 20000"
kill -TERM "$orphan"
wait_until "the orphan stopped" 300 sh -c "! kill -0 $orphan 2> /dev/null"
wait_until "the new copy took the folder" 300 grep -q "is free after" "$TMP/s/jobs/sd-2/slurm.out"
stopped=$(sed -n 's/.*stopped at step \([0-9]*\) (SIGTERM).*/\1/p' "$TMP/s/jobs/sd-2/slurm.out" | tail -n 1)
[ "$stopped" = 20000 ] || fail "the orphan did not checkpoint its step 20000 on SIGTERM: $(cat "$TMP/s/jobs/sd-2/slurm.out")"
# the orphan's script writes its word after its run has exited: waited for, not assumed
wait_until "the orphan's script stood down" 300 grep -q "this copy is restart 0 and the job is at restart 1: not requeued" \
    "$TMP/s/jobs/sd-2/slurm.out"
wait_until "the new copy resumed" 300 grep -q "resuming .* from checkpoint-$(printf %012d "$stopped").h5" \
    "$TMP/s/jobs/sd-2/slurm.out"
measured "slurmstepd SIGKILL: requeued after $t_requeue s while the orphan held the folder; the new copy waited for the lock (from $t_wait s); orphan stopped with SIGTERM at step $stopped; the new copy resumed from that checkpoint"
wait_for sd-2 'j["state"] == "done"' 300
client result sd-2 --json > "$TMP/result-b.json" || fail "result sd-2"
same_result "$TMP/result-b.json" "$TMP/ref/result.json"
[ "$(slurm_jobs_of sd-2)" -eq 1 ] || fail "sd-2 has $(slurm_jobs_of sd-2) Slurm jobs"
[ "$(restarts "$s2")" = 1 ] || fail "sd-2 restarted $(restarts "$s2") times, expected once"
stop_daemon s
note ok
