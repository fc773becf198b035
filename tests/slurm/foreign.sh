# foreign.sh -- issue 17, defect 4: Slurm reuses job ids; a Slurm job id
# that now shows another job's comment is not this job's.
#   f-1  runs on Slurm (held at its start); its Slurm job id then shows
#        another job's comment (fake squeue and scontrol: the id Slurm gave
#        to another job) and the client cancels f-1: f-1 ends cancelled and
#        that foreign job is never scancelled.
#   f-2  the same without the cancel: the server lets go of the foreign job
#        and submits f-2 again as a Slurm job of its own.
. "$(dirname "$0")/lib.sh"
. "$(dirname "$0")/fake.sh"

tiny_scene "$TMP/tiny.json" 4
DUSTDEM_HOLD=start
export DUSTDEM_HOLD

start_slurm_daemon s
for id in f-1 f-2; do
    client submit "$TMP/tiny.json" --id "$id" > /dev/null 2>&1 || fail "submit $id"
done
wait_until "f-1 held at its start on Slurm" 300 held "$TMP/s/jobs/f-1" start
wait_until "f-2 held at its start on Slurm" 300 held "$TMP/s/jobs/f-2" start
s1=$(sid f-1)
s2=$(sid f-2)
[ "$(sq_state "$s1")" = RUNNING ] && [ "$(sq_state "$s2")" = RUNNING ] || fail "not running: $s1 $s2"
echo "$s1" >> "$FAKE/foreign"
echo "$s2" >> "$FAKE/foreign"
fake_listings 1
note "Slurm jobs $s1 (f-1) and $s2 (f-2) now show another job's comment"

client cancel f-1 > /dev/null 2>&1 || fail "cancel f-1"
wait_for f-1 'j["state"] == "cancelled"' 60
fake_listings 2
grep -qw -- "$s1" "$FAKE/scancel.log" && fail "cancelling f-1 scancelled Slurm job $s1, another job's"
new_sid() { _s=$(sid f-2); [ -n "$_s" ] && [ "$_s" != "$s2" ]; }
wait_until "f-2 let go of Slurm job $s2 (another job's now) and submitted again" 120 new_sid
s2b=$(sid f-2)
[ "$(json "$TMP/s/jobs/f-2/slurm.json" 'r["attempt"]')" = 2 ] || fail "f-2: attempt $(json "$TMP/s/jobs/f-2/slurm.json" 'r["attempt"]'), not 2"
wait_for f-2 'j["state"] == "running" and "'"$s2b"'" in j.get("message", "")' 60
grep -q "job=f-2 adopted Slurm job $s2\b" "$TMP/s.log" && fail "f-2 adopted the foreign job $s2"
fake_listings 2
for x in "$s1" "$s2"; do
    grep -qw -- "$x" "$FAKE/scancel.log" && fail "scancel of Slurm job $x, another job's: $(cat "$FAKE/scancel.log")"
    [ "$(sq_state "$x")" = RUNNING ] || fail "Slurm job $x, another job's, is $(sq_state "$x")"
done
note "f-1 cancelled without scancel of $s1; f-2 submitted again as $s2b; $s1 and $s2 untouched"
client cancel f-2 > /dev/null 2>&1 || fail "cancel f-2"
wait_for f-2 'j["state"] == "cancelled"' 60
wait_until "Slurm job $s2b of f-2 cancelled" 300 sq_gone_or "$s2b" CANCELLED
stop_daemon s
note ok
