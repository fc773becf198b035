# restart.sh -- the daemon killed with SIGKILL while its jobs run on Slurm,
# and started again: nothing is lost and nothing runs twice.
#   r-1  finishes on Slurm while the daemon is down: the new daemon finds
#        its Slurm job COMPLETED and result.json in the folder: done, not
#        submitted again.
#   r-2  still running when the daemon comes back (frozen with SIGSTOP while
#        the daemon is down, so that it is), and its slurm.json is
#        rewound to what a daemon killed between sbatch and recording the id
#        leaves ("submitting", no id): re-adopted by its comment token, the
#        id recorded, not submitted again.
# Then SIGTERM: the daemon exits 0 at once and leaves r-2 running on Slurm;
# started once more, it adopts r-2 again.  Both results equal `dustdemd run`
# on this machine; each job is one Slurm job, attempt 1.
. "$(dirname "$0")/lib.sh"

# both runs last about 20 s of this build (timed): r-2 must still run when it
# is frozen, some 5 s after it started, and r-1 end while the daemon is down
LONG_SECONDS=20 long_job
submit_running r-1
s1=$SID
wait_until "r-1 past step 5000" 120 running r-1 "" 5000
submit_running r-2
s2=$SID

kill -9 "$PID_s"
wait "$PID_s" 2> /dev/null
t_kill=$(t_now)
step2=$(pj r-2 step)
r2_moved() { [ "$(pj r-2 step)" -gt "$step2" ] 2> /dev/null; }
wait_until "r-2 going on while the daemon is down" 30 r2_moved
run2=$(pj r-2 pid)
[ "$(pj r-2 state)" = running ] && [ -n "$run2" ] || fail "r-2 ended before it could be frozen (state $(pj r-2 state)): the scene is too short for this machine"
freeze "$run2" || fail "SIGSTOP of r-2's run (pid $run2) failed"
r2_stopped() { case $(ps -o stat= -p "$run2" 2> /dev/null) in *T*) return 0 ;; esac; return 1; }
wait_until "r-2's run (pid $run2) stopped by SIGSTOP" 10 r2_stopped
wait_run r-1 'r["state"] == "done"' 180
# the window between sbatch and the record
python3 - "$TMP/s/jobs/r-2/slurm.json" << 'PY'
import json, sys
r = json.load(open(sys.argv[1]))
r["slurm_job_id"], r["state"] = None, "submitting"
open(sys.argv[1], "w").write(json.dumps(r) + "\n")
PY
note "daemon killed; r-1 finished meanwhile ($(since "$t_kill") s later), r-2 runs on; slurm.json of r-2 rewound to 'submitting'"

t0=$(t_now)
start_slurm_daemon s
wait_for r-1 'j["state"] == "done"' 30
wait_until "r-2 re-adopted" 30 grep -q "job=r-2 adopted Slurm job $s2 (RUNNING), found by its comment" "$TMP/s.log"
t_adopt=$(since "$t0")
wait_for r-2 'j["state"] == "running" and "RUNNING" in j.get("message", "")' 30
kill -CONT "$run2"
[ "$(sid r-2)" = "$s2" ] || fail "r-2's record names $(sid r-2), not $s2"
measured "daemon SIGKILL and restart: r-1 (finished on Slurm meanwhile) known done at start, r-2 re-adopted by its comment (no record of its id) $(log_gap 'listening on' 'job=r-2 adopted') s after the daemon listened (client saw both within $t_adopt s of launching it)"

stop_daemon s
measured "SIGTERM with a job on Slurm: the daemon exited 0, $(log_gap 'SIGTERM: stopping' 'stopped cleanly') s after the signal, leaving Slurm job $s2 $(sq_state "$s2")"
[ "$(sq_state "$s2")" = RUNNING ] || [ "$(sq_state "$s2")" = COMPLETED ] || fail "SIGTERM stopped r-2: $(sq_state "$s2")"
start_slurm_daemon s
wait_for r-2 'j["state"] == "done"' 180

long_ref_wait
for id in r-1 r-2; do
    client result "$id" --json > "$TMP/$id.json" || fail "result $id"
    same_result "$TMP/$id.json" "$TMP/ref/result.json"
    [ "$(slurm_jobs_of "$id")" -eq 1 ] || fail "$id has $(slurm_jobs_of "$id") Slurm jobs"
    [ "$(json "$TMP/s/jobs/$id/slurm.json" 'r["attempt"]')" = 1 ] || fail "$id was submitted again"
done
[ "$(sid r-1)" = "$s1" ] || fail "r-1's record changed"
stop_daemon s
note ok
