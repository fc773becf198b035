# timelimit.sh -- the time limit reached, twice: Slurm's warning before the
# limit (the USR1 of --signal=B:USR1@N, delivered here on demand with
# `scancel --batch --signal=USR1`, as Slurm does it, so the test does not
# wait for a real limit) makes the run checkpoint and exit 4, and the job
# script requeue the job (scontrol requeue); the job runs again in the next
# window (restart 1, then 2) from exactly that checkpoint, and ends with the
# result of `dustdemd run` on this machine.  One Slurm job all along.  Each
# window's run is held at a step (DUSTDEM_HOLD, inherited from the server:
# 20000, then 40000, then 60000, a checkpoint every 10000 steps) when the
# warning comes or the test looks, so each stops, and resumes, at a known
# step however fast the machine.
. "$(dirname "$0")/lib.sh"

LONG_TIME=2e-6 LONG_EVERY=10000 LONG_HOLD=tl-1/step:20000,tl-1/step:40000,tl-1/step:60000 long_job
submit_held tl-1 step:20000
s1=$SID
# stopped_at STEP: the run said (slurm.out, appended by every window) that
# it stopped at STEP on SIGUSR1 and the job script that it requeues the job
stopped_at() {
    grep -q "stopped at step $1 (SIGUSR1)" "$(jdir tl-1)/slurm.out" 2> /dev/null &&
        [ "$(grep -c 'checkpointed (USR1): requeueing job' "$(jdir tl-1)/slurm.out")" -ge "$2" ]
}

step=20000
for window in 1 2; do
    # held at $step in restart $((window - 1)): the warning comes there
    t0=$(t_now)
    scancel --batch --signal=USR1 "$s1" || fail "scancel --batch --signal=USR1"
    wait_until "checkpoint at step $step after USR1 ($window)" 300 stopped_at "$step" "$window"
    t_ckpt=$(since "$t0")
    [ -f "$(jdir tl-1)/checkpoint-$(printf %012d "$step").h5" ] || fail "no checkpoint of step $step"
    # requeued: the next window resumes from $step and holds at the next
    # step (past the one it resumed from: a window without progress is not
    # requeued)
    next=$((step + 20000))
    await_hold "$(jdir tl-1)" step:$next
    t_back=$(since "$t0")
    [ "$(pj tl-1 slurm_restarts)" = "$window" ] || fail "held at step $next in restart $(pj tl-1 slurm_restarts), not $window"
    [ "$(progress tl-1 'r["resumed_step"]')" = "$step" ] || fail "window $((window + 1)) did not resume from step $step"
    [ "$(restarts "$s1")" = "$window" ] || fail "Slurm counts $(restarts "$s1") restarts, expected $window"
    measured "window $window: USR1 -> checkpoint at step $step and exit 4 in $t_ckpt s; requeued, running again (restart $window, resumed from step $step) $t_back s after the signal"
    step=$next
done
release "$(jdir tl-1)" step:60000

wait_for tl-1 'j["state"] == "done"' 300
client result tl-1 --json > "$TMP/result.json" || fail "result"
long_ref_wait
same_result "$TMP/result.json" "$TMP/ref/result.json"
[ "$(slurm_jobs_of tl-1)" -eq 1 ] || fail "tl-1 has $(slurm_jobs_of tl-1) Slurm jobs"
[ "$(grep -c 'checkpointed (USR1): requeueing job' "$TMP/s/jobs/tl-1/slurm.out")" -eq 2 ] ||
    fail "slurm.out does not show two self-requeues: $(cat "$TMP/s/jobs/tl-1/slurm.out")"
[ "$(json "$TMP/s/jobs/tl-1/slurm.json" 'r["attempt"]')" = 1 ] || fail "the server submitted it more than once"
note "three windows, one Slurm job ($s1), result equal to dustdemd run"
stop_daemon s
note ok
