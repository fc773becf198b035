# listing.sh -- issue 17, defect 5: what squeue does not list is not taken
# for gone on its word.  b-1 runs on Slurm (held at its start) while the
# server's listings come back blank (fake squeue, exit 0, no line): scontrol
# still shows its Slurm job, so it is followed on and never submitted again.
# Then a second live Slurm job carrying b-1's comment appears (an sbatch
# twice): the server cancels it and keeps the one its slurm.json names.
# Released, b-1 ends done with the result of `dustdemd run`, attempt 1.
. "$(dirname "$0")/lib.sh"
. "$(dirname "$0")/fake.sh"

tiny_scene "$TMP/tiny.json" 4
ref_run "$TMP/tiny.json" "$TMP/ref"
DUSTDEM_HOLD=start
export DUSTDEM_HOLD
attempt() { json "$TMP/s/jobs/$1/slurm.json" 'r["attempt"]'; }

start_slurm_daemon s
client submit "$TMP/tiny.json" --id b-1 > /dev/null 2>&1 || fail "submit b-1"
wait_until "b-1 held at its start on Slurm" 300 held "$TMP/s/jobs/b-1" start
s1=$(sid b-1)
[ "$(sq_state "$s1")" = RUNNING ] || fail "Slurm job $s1 of b-1 is $(sq_state "$s1")"

# blank listings: two in a row made the server submit b-1 a second time
touch "$FAKE/blank"
want=$(($(fake_count blank.n) + 8))
blanks() { [ "$(fake_count blank.n)" -ge "$want" ]; }
wait_until "8 blank listings" 120 blanks
rm -f "$FAKE/blank"
fake_listings 2
[ "$(sid b-1)" = "$s1" ] || fail "b-1 now names Slurm job $(sid b-1), not $s1"
[ "$(attempt b-1)" = 1 ] || fail "b-1 was submitted again during blank listings (attempt $(attempt b-1))"
[ "$(slurm_jobs_of b-1)" -eq 1 ] || fail "b-1 has $(slurm_jobs_of b-1) Slurm jobs"
grep -q "job=b-1 Slurm job $s1 is RUNNING to scontrol but missing from squeue's listing" "$TMP/s.log" ||
    fail "no word of the listing that missed $s1"
[ "$(sq_state "$s1")" = RUNNING ] || fail "Slurm job $s1 is $(sq_state "$s1")"
note "8 blank listings: Slurm job $s1 followed on (scontrol), b-1 not submitted again"

# a second live Slurm job of b-1
inst=$(cat "$TMP/s/slurm/instance")
dup=$(sbatch --parsable --comment="dustdem:$inst:b-1" --job-name=dustdem-b-1 --output=/dev/null --wrap "exec tail -f /dev/null") ||
    fail "sbatch of the second Slurm job"
wait_until "the second Slurm job $dup of b-1 cancelled" 300 sq_gone_or "$dup" CANCELLED
grep -q "job=b-1 scancel $dup: a second live Slurm job of this job" "$TMP/s.log" || fail "no word of the scancel of $dup"
[ "$(sq_state "$s1")" = RUNNING ] || fail "Slurm job $s1 (kept) is $(sq_state "$s1")"
[ "$(sid b-1)" = "$s1" ] || fail "b-1 now names Slurm job $(sid b-1), not $s1"
note "second Slurm job $dup of b-1 cancelled, $s1 kept"

rm -f "$TMP/s/jobs/b-1/hold.start"
wait_for b-1 'j["state"] == "done"' 120
client result b-1 --json > "$TMP/b-1.json" || fail "result b-1"
same_result "$TMP/b-1.json" "$TMP/ref/result.json"
[ "$(attempt b-1)" = 1 ] || fail "b-1 was submitted again (attempt $(attempt b-1))"
stop_daemon s
note ok
