# queued.sh -- issue 17, defect 7: cancelling a queued job cancels the
# Slurm job the server knows of.  q-1 and q-2 are left running on Slurm
# (held at their start) by a server stopped with SIGTERM; started again with
# --slurm-max-jobs 1 it adopts one and queues the other; the client cancels
# the queued one: its Slurm job is scancelled (found by its comment token or
# its recorded id), the adopted one runs on.
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/tiny.json" 4
DUSTDEM_HOLD=start
export DUSTDEM_HOLD

start_slurm_daemon q
for id in q-1 q-2; do
    client submit "$TMP/tiny.json" --id "$id" > /dev/null 2>&1 || fail "submit $id"
done
wait_until "q-1 held at its start on Slurm" 300 held "$TMP/q/jobs/q-1" start
wait_until "q-2 held at its start on Slurm" 300 held "$TMP/q/jobs/q-2" start
stop_daemon q
q1=$(sid q-1 q)
q2=$(sid q-2 q)
[ "$(sq_state "$q1")" = RUNNING ] && [ "$(sq_state "$q2")" = RUNNING ] || fail "SIGTERM stopped the Slurm jobs: $q1 $(sq_state "$q1"), $q2 $(sq_state "$q2")"
start_slurm_daemon q --slurm-max-jobs 1
st() { client status "$1" --json > "$TMP/st.json" 2> /dev/null && json "$TMP/st.json" 'r["jobs"][0]["state"]'; }
one_adopted() { grep -q "job=q-[12] adopted Slurm job" "$TMP/q.log"; }
wait_until "one of q-1, q-2 adopted" 60 one_adopted
if [ "$(st q-1)" = queued ]; then queued=q-1 qs=$q1 other=q-2 os=$q2; else queued=q-2 qs=$q2 other=q-1 os=$q1; fi
[ "$(st "$queued")" = queued ] || fail "neither q-1 ($(st q-1)) nor q-2 ($(st q-2)) is queued"
client cancel "$queued" > /dev/null 2>&1 || fail "cancel $queued"
wait_for "$queued" 'j["state"] == "cancelled"' 30
wait_until "Slurm job $qs of the queued job $queued cancelled" 300 sq_gone_or "$qs" CANCELLED
[ "$(sq_state "$os")" = RUNNING ] || fail "Slurm job $os of $other is $(sq_state "$os")"
note "queued $queued cancelled: its Slurm job $qs scancelled; $other still on Slurm as $os"
stop_daemon q
note ok
