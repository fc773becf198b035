# roundtrip.sh -- dustdemd serve --executor slurm against a real Slurm: a job
# submitted with the client becomes one Slurm batch job (sbatch --parsable,
# recorded in the job folder), Slurm's state shows in `dustdem status`, and
# the result equals `dustdemd run` of the same scene on this machine (every
# byte of result.json but wall_seconds).  Nothing a client sends reaches a
# shell: names with quotes, $(...), backticks and ; run as plain labels (a
# newline is refused by the protocol)
# (the canary files they would create never appear, the name comes back
# intact, and it never reaches Slurm); hostile job ids are refused before
# anything reaches Slurm; extra sbatch arguments are passed as argv (a
# $(...) in one stays text); options the executor sets itself, words that
# are not options, and a partition outside the safe alphabet are refused at
# start (exit 2).  cancel becomes scancel (of a run held at step 1000:
# DUSTDEM_HOLD in the server's environment, inherited by its Slurm jobs).  The run's decidable step (its
# progress.json) reaches the job's status.
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/tiny.json" 4
long_scene "$TMP/long.json"
ref_run "$TMP/tiny.json" "$TMP/ref"

# -- refused configurations (usage errors, nothing started)
for bad in "--slurm-sbatch-args=--time=5" "--slurm-sbatch-args=--comment=x" "--slurm-sbatch-args=positional" \
    "--slurm-partition=debug;touch" "--slurm-time=2-00:00" "--slurm-dustdemd=relative/dustdemd" "--executor=pbs"; do
    "$DUSTDEMD" serve --state "$TMP/refused" --bind "ipc://$TMP/refused.sock" --executor slurm "$bad" \
        > /dev/null 2> "$TMP/refused.err"
    rc=$?
    [ $rc -eq 2 ] || fail "serve $bad: exit $rc, expected 2"
    [ -s "$TMP/refused.err" ] || fail "serve $bad: no message"
done
note "refused: reserved sbatch options, positional words, unsafe partition, bad time, relative path, unknown executor"

# -- a hostile but harmless extra argument, passed as one argv word
DUSTDEM_HOLD=long-1/step:1000 start_slurm_daemon s "--slurm-sbatch-args=--mail-type=END --mail-user=\$(touch\${IFS}$TMP/canary-args)"

hostile='x"y'"'"'z $(touch '"$TMP"'/canary-name) `touch '"$TMP"'/canary-tick`; touch '"$TMP"'/canary-semi'
client submit "$TMP/tiny.json" --id tiny-1 --name "$hostile" > /dev/null 2> "$TMP/submit.err" || fail "submit: $(cat "$TMP/submit.err")"
wait_for tiny-1 'j["state"] == "done"' 300
client result tiny-1 --json > "$TMP/result.json" || fail "result --json"
same_result "$TMP/result.json" "$TMP/ref/result.json"
s1=$(sid tiny-1)
echo "$s1" | grep -Eq '^[0-9]+$' || fail "no Slurm job id recorded: '$s1'"
[ "$(sq_state "$s1")" = COMPLETED ] || fail "Slurm job $s1 is $(sq_state "$s1"), not COMPLETED"
client status tiny-1 --json > "$TMP/st.json" || fail "status"
[ "$(json "$TMP/st.json" 'r["jobs"][0]["name"]')" = "$hostile" ] || fail "the name did not come back intact"
# the stopping rule's numbers come through the run's progress.json: the decidable step stays, no ETA to it
ds=$(json "$TMP/s/jobs/tiny-1/progress.json" 'r["decidable_step"]')
[ "$(json "$TMP/st.json" "(lambda j: $ds > 0 and j['decidable_step'] == $ds and j['decidable_time'] > 0 and 'eta_decidable_s' not in j)(r['jobs'][0])")" = True ] ||
    fail "decidable step through Slurm: progress.json $ds, status $(cat "$TMP/st.json")"
for c in canary-args canary-name canary-tick canary-semi; do
    [ ! -e "$TMP/$c" ] || fail "$c exists: client text reached a shell"
done
scontrol -o show job "$s1" > "$TMP/show.txt"
grep -q "JobName=dustdem-tiny-1 " "$TMP/show.txt" || fail "job name: $(cat "$TMP/show.txt")"
grep -qF "MailUser=\$(touch\${IFS}$TMP/canary-args) " "$TMP/show.txt" ||
    fail "the extra argument did not reach sbatch as one word: $(cat "$TMP/show.txt")"
grep -qF 'x"y' "$TMP/show.txt" && fail "the client's name reached Slurm"
note "done through Slurm job $s1, result equal to dustdemd run; hostile name and argument stayed text"

# -- hostile ids: refused by the server, nothing reaches Slurm
before=$(squeue -h -t all -u "$(id -u)" -o %A | wc -l)
for id in 'a;b' '$(touch x)' '../x' 'a b' '-x' "$(printf 'a\nb')" 'a`b`'; do
    client submit "$TMP/tiny.json" --id "$id" > /dev/null 2>&1 && fail "id '$id' was accepted"
done
client submit "$TMP/tiny.json" --id nl-1 --name "$(printf 'a\n$(touch %s/canary-nl)' "$TMP")" > /dev/null 2>&1 &&
    fail "a name with a newline was accepted"
# each refusal was the server's reply: nothing was submitted before or after it
[ "$(squeue -h -t all -u "$(id -u)" -o %A | wc -l)" -eq "$before" ] || fail "a refused id or name made a Slurm job"
[ ! -e "$TMP/canary-nl" ] || fail "canary-nl exists"

# -- cancel: scancel, the job ends cancelled, Slurm says CANCELLED
client submit "$TMP/long.json" --id long-1 > /dev/null 2>&1 || fail "submit long-1"
await_hold "$(jdir long-1)" step:1000
wait_for long-1 'j["state"] == "running" and "RUNNING" in j.get("message", "")' 300
s2=$(sid long-1)
t0=$(t_now)
client cancel long-1 > /dev/null || fail "cancel"
wait_until "Slurm job $s2 cancelled" 300 sh -c "[ \"\$(squeue -h -t all -j $s2 -o %T)\" = CANCELLED ]"
measured "cancel -> Slurm job CANCELLED in $(since "$t0") s"
wait_for long-1 'j["state"] == "cancelled"' 300
client result long-1 > /dev/null 2>&1 && fail "result of a cancelled job"
[ "$(slurm_jobs_of long-1)" -eq 1 ] || fail "long-1 has $(slurm_jobs_of long-1) Slurm jobs"
stop_daemon s
note ok
