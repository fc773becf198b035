# nodefail.sh -- the node marked DOWN while the job runs (scontrol update
# State=DOWN, as when Slurm gives up on a node): Slurm kills the job and
# requeues it (--requeue); the run, sent SIGTERM, writes a checkpoint on its
# way out.  After State=RESUME the job runs again on the node, resumes from
# the newest checkpoint in its folder, and ends with the result of
# `dustdemd run` on this machine.  The server never submits it again: one
# Slurm job, attempt 1.  The run is held at step 20000 (DUSTDEM_HOLD,
# inherited from the server; a checkpoint every 10000 steps) when the node
# goes DOWN: its checkpoint on the way out is of that step on any machine.
. "$(dirname "$0")/lib.sh"

LONG_TIME=2e-6 LONG_EVERY=10000 LONG_HOLD=nf-1/step:20000 long_job
submit_held nf-1 step:20000
s1=$SID
step_before=20000

t0=$(t_now)
scontrol update NodeName=localhost State=DOWN Reason=dustdem-test || fail "scontrol update State=DOWN"
wait_until "requeued after DOWN" 300 sh -c "[ \"\$(squeue -h -j $s1 -o %T)\" = PENDING ]"
t_requeue=$(since "$t0")
wait_until "the old copy gone" 300 run_gone nf-1
newest=$(ls "$TMP/s/jobs/nf-1"/checkpoint-*.h5 | sort | tail -n 1 | sed 's/.*checkpoint-0*\([0-9][0-9]*\)\.h5/\1/')
t_old=$(since "$t0")
[ "$newest" = 20000 ] || fail "the newest checkpoint is of step $newest, not 20000, where the run was held"
note "node DOWN at step $step_before: job PENDING after $t_requeue s, old copy gone after $t_old s, newest checkpoint step $newest"
t1=$(t_now)
scontrol update NodeName=localhost State=RESUME || fail "scontrol update State=RESUME"
wait_run nf-1 'r["slurm_restarts"] >= 1 and r["state"] in ("running", "done")' 300
t_back=$(since "$t1")
[ "$(progress nf-1 'r["resumed_step"]')" = "$newest" ] ||
    fail "resumed from step $(progress nf-1 'r["resumed_step"]'), not the newest checkpoint $newest"
measured "node DOWN: requeued (PENDING) $t_requeue s after DOWN, old copy ended after $t_old s; after RESUME running again in $t_back s, resumed from the newest checkpoint (step $newest; DOWN came at step $step_before)"

wait_for nf-1 'j["state"] == "done"' 300
client result nf-1 --json > "$TMP/result.json" || fail "result"
long_ref_wait
same_result "$TMP/result.json" "$TMP/ref/result.json"
[ "$(slurm_jobs_of nf-1)" -eq 1 ] || fail "nf-1 has $(slurm_jobs_of nf-1) Slurm jobs"
[ "$(json "$TMP/s/jobs/nf-1/slurm.json" 'r["attempt"]')" = 1 ] || fail "the server submitted it again"
stop_daemon s
note ok
