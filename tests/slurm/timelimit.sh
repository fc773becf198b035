# timelimit.sh -- the time limit reached, twice: Slurm's warning before the
# limit (the USR1 of --signal=B:USR1@N, delivered here on demand with
# `scancel --batch --signal=USR1`, as Slurm does it, so the test does not
# wait for a real limit) makes the run checkpoint and exit 4, and the job
# script requeue the job (scontrol requeue); the job runs again in the next
# window (restart 1, then 2) from exactly that checkpoint, and ends with the
# result of `dustdemd run` on this machine.  One Slurm job all along.
. "$(dirname "$0")/lib.sh"

long_job
client submit "$TMP/long.json" --id tl-1 > /dev/null 2>&1 || fail "submit"
wait_until "tl-1 on Slurm" 60 test -f "$TMP/s/jobs/tl-1/slurm.json"
s1=$(sid tl-1)
# the stop of restart $1, its numbers read at once (the next restart soon
# rewrites the file)
stopped_run() {
    [ "$(pj tl-1 state)" = stopped ] || return 1
    cp "$TMP/s/jobs/tl-1/progress.json" "$TMP/stop.json" 2> /dev/null || return 1
    [ "$(json "$TMP/stop.json" 'r["state"], r["slurm_restarts"]')" = "('stopped', $1)" ]
}
back_in() {
    [ "$(pj tl-1 slurm_restarts)" = "$1" ] && [ "$(pj tl-1 state)" != stopped ]
}

step=0
for window in 1 2; do
    # past the step it resumed from: a window without progress is not requeued
    wait_until "restart $((window - 1)) running" 90 running tl-1 $((window - 1)) "$step"
    t0=$(t_now)
    scancel --batch --signal=USR1 "$s1" || fail "scancel --batch --signal=USR1"
    wait_until "checkpoint after USR1 ($window)" 30 stopped_run $((window - 1))
    [ "$(json "$TMP/stop.json" 'r["exit_status"]')" = 4 ] || fail "exit $(json "$TMP/stop.json" 'r["exit_status"]') after USR1, expected 4"
    t_ckpt=$(json "$TMP/stop.json" "'%.2f' % (r['updated'] - $t0)")
    step=$(json "$TMP/stop.json" 'r["checkpoint_step"]')
    [ "$(json "$TMP/stop.json" 'r["step"]')" = "$step" ] || fail "stopped at a step without its checkpoint: $(cat "$TMP/stop.json")"
    wait_until "requeued and running again ($window)" 90 back_in "$window"
    t_back=$(since "$t0")
    # held while the test looks (on a loaded machine the checks below may
    # take longer than what is left of the run)
    run=$(pj tl-1 pid)
    kill -STOP "$run" 2> /dev/null
    [ "$(progress tl-1 'r["resumed_step"]')" = "$step" ] || fail "window $((window + 1)) did not resume from step $step"
    [ "$(restarts "$s1")" = "$window" ] || fail "Slurm counts $(restarts "$s1") restarts, expected $window"
    kill -CONT "$run" 2> /dev/null
    measured "window $window: USR1 -> checkpoint at step $step and exit 4 in $t_ckpt s; requeued, running again (restart $window, resumed from step $step) $t_back s after the signal"
done

wait_for tl-1 'j["state"] == "done"' 180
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
