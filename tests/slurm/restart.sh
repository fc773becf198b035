# restart.sh -- the daemon killed with SIGKILL while its jobs run on Slurm,
# and started again: nothing is lost and nothing runs twice.
#   r-1  finishes on Slurm while the daemon is down (held at step 20000
#        until the daemon is dead, then released): the new daemon finds its
#        Slurm job COMPLETED and result.json in the folder: done, not
#        submitted again.
#   r-2  still running when the daemon comes back (held at step 20000, and
#        once the daemon is dead released to its next hold, step 40000,
#        where it stays until the end of the test: it goes on without the
#        daemon), and its slurm.json is rewound to what a daemon killed
#        between sbatch and recording the id leaves ("submitting", no id):
#        re-adopted by its comment token, the id recorded, not submitted
#        again.
# Then SIGTERM: the daemon exits 0 at once and leaves r-2 running on Slurm;
# started once more, it adopts r-2 again, which is then released.  Both
# results equal `dustdemd run` on this machine; each job is one Slurm job,
# attempt 1.  (DUSTDEM_HOLD in the server's environment: its Slurm jobs
# inherit it.)
. "$(dirname "$0")/lib.sh"

LONG_TIME=2e-6 LONG_HOLD=r-1/step:20000,r-2/step:20000,r-2/step:40000 long_job
submit_held r-1 step:20000
s1=$SID
submit_held r-2 step:20000
s2=$SID

kill -9 "$PID_s"
wait "$PID_s" 2> /dev/null
t_kill=$(t_now)
run2=$(pj r-2 pid)
release "$(jdir r-1)" step:20000
release "$(jdir r-2)" step:20000
await_hold "$(jdir r-2)" step:40000 # r-2 goes on while the daemon is down
[ "$(pj r-2 state)" = running ] && [ "$(pj r-2 pid)" = "$run2" ] || fail "r-2's run is not the one that was held"
wait_run r-1 'r["state"] == "done"' 300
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
wait_for r-1 'j["state"] == "done"' 300
wait_until "r-2 re-adopted" 300 grep -q "job=r-2 adopted Slurm job $s2 (RUNNING), found by its comment" "$TMP/s.log"
t_adopt=$(since "$t0")
wait_for r-2 'j["state"] == "running" and "RUNNING" in j.get("message", "")' 300
[ "$(sid r-2)" = "$s2" ] || fail "r-2's record names $(sid r-2), not $s2"
measured "daemon SIGKILL and restart: r-1 (finished on Slurm meanwhile) known done at start, r-2 re-adopted by its comment (no record of its id) $(log_gap 'listening on' 'job=r-2 adopted') s after the daemon listened (client saw both within $t_adopt s of launching it)"

stop_daemon s
measured "SIGTERM with a job on Slurm: the daemon exited 0, $(log_gap 'SIGTERM: stopping' 'stopped cleanly') s after the signal, leaving Slurm job $s2 $(sq_state "$s2")"
[ "$(sq_state "$s2")" = RUNNING ] || fail "SIGTERM stopped r-2: $(sq_state "$s2")"
held "$(jdir r-2)" step:40000 || fail "r-2 is no longer held at step 40000"
start_slurm_daemon s
wait_until "r-2 adopted again" 300 sh -c "[ \"\$(grep -c 'job=r-2 adopted Slurm job $s2' '$TMP/s.log')\" -ge 2 ]"
release "$(jdir r-2)" step:40000
wait_for r-2 'j["state"] == "done"' 300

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
