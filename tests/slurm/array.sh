# array.sh -- a campaign without the server: deploy/slurm/campaign.sh submit
# runs one array task of deploy/slurm/dustdem-job.sh per run folder
# DIR/<run-id>/scene.json, task i the run on line i + 1 of DIR/runs.txt (the
# layout of `dustdemd campaign expand`; here made by hand, in an order that
# is not the folders' sorted one, and without runs.txt the folders in C-locale
# order; one name full of shell syntax).
# One task gets the time-limit warning (USR1) mid-run, held at step 1000
# (DUSTDEM_HOLD=run-c/step:1000 in the environment of the submission, which
# the tasks inherit): it checkpoints at that step, requeues itself (that task
# only) and continues from there.  Every folder ends with the
# result of `dustdemd run` of its scene on this machine; campaign.sh status
# counts them.  The script alone: a window that ends without progress is
# not requeued.  And a real campaign: `dustdemd campaign expand`, the array
# over its runs.txt, campaign.sh status and report.
. "$(dirname "$0")/lib.sh"

runs="$TMP/runs"
odd='b run;$(touch canary)`touch canary`'
mkdir -p "$runs/$odd" "$runs/run-a" "$runs/run-c"
tiny_scene "$runs/$odd/scene.json" 4
tiny_scene "$runs/run-a/scene.json" 4
sed -i 's/"seed": 3/"seed": 4/' "$runs/run-a/scene.json"
long_scene "$runs/run-c/scene.json"
for r in "$odd" run-a run-c; do
    ref_run "$runs/$r/scene.json" "$TMP/ref/$r"
done
printf 'run-c\n%s\nrun-a\n' "$odd" > "$runs/runs.txt"

DUSTDEM_HOLD=run-c/step:1000 DUSTDEMD=$DUSTDEMD sh "$SRC/deploy/slurm/campaign.sh" submit "$runs" "--output=$TMP/task-%A_%a.out" \
    -- --progress-every 1 > "$TMP/submit.out" 2> "$TMP/submit.err" || fail "campaign.sh submit: $(cat "$TMP/submit.err")"
a=$(cat "$TMP/submit.out")
echo "$a" | grep -Eq '^[0-9]+$' || fail "campaign.sh submit printed '$a', not an array job id"
# the long run is task 0 (the first line of runs.txt)
await_hold "$runs/run-c" step:1000
t0=$(t_now)
scancel --batch --signal=USR1 "${a}_0" || fail "USR1 to task 0"
wait_until "run-c requeued and running again" 300 sh -c \
    "grep -q '\"slurm_restarts\":[[:space:]]*1' '$runs/run-c/progress.json' 2> /dev/null"
wait_until "run-c resumed from its checkpoint of step 1000" 300 grep -q "resuming .* from checkpoint-000000001000.h5" \
    "$runs/run-c/slurm.out"
measured "array task 0: USR1 -> checkpoint, requeue of that task alone, running again $(since "$t0") s after the signal"
wait_until "every task done" 300 sh -c "[ -z \"\$(squeue -h -j $a -o %i)\" ]"
for r in "$odd" run-a run-c; do
    same_result "$runs/$r/result.json" "$TMP/ref/$r/result.json"
done
[ -z "$(find "$TMP" -name 'canary*')" ] || fail "a folder name reached a shell"
grep -q 'checkpointed (USR1): requeueing job' "$runs/run-c/slurm.out" || fail "run-c did not requeue itself"
[ "$(grep -c 'Slurm job' "$runs/run-a/slurm.out")" -eq 1 ] || fail "run-a ran more than once"
sh "$SRC/deploy/slurm/campaign.sh" status "$runs" > "$TMP/status.out" || fail "campaign.sh status"
grep -q "^3 done, 0 failed, 0 not finished (of 3)" "$TMP/status.out" || fail "status: $(cat "$TMP/status.out")"

# without runs.txt: the folders in C-locale order
mkdir -p "$TMP/plain/x1" "$TMP/plain/X0"
tiny_scene "$TMP/plain/x1/scene.json" 4
tiny_scene "$TMP/plain/X0/scene.json" 4
b=$(DUSTDEMD=$DUSTDEMD sh "$SRC/deploy/slurm/campaign.sh" submit "$TMP/plain" "--output=$TMP/plain-%a.out" 2> "$TMP/submit.err") ||
    fail "campaign.sh submit (no runs.txt): $(cat "$TMP/submit.err")"
wait_until "the plain array done" 120 sh -c "[ -z \"\$(squeue -h -j $b -o %i)\" ]"
grep -q "Slurm job ${b}_0 " "$TMP/plain/X0/slurm.out" || fail "task 0 is not X0 (C order): $(cat "$TMP/plain"/*/slurm.out)"
grep -q "Slurm job ${b}_1 " "$TMP/plain/x1/slurm.out" || fail "task 1 is not x1"
same_result "$TMP/plain/X0/result.json" "$TMP/ref/$odd/result.json"

# a window that makes no progress is not requeued (else a --signal margin
# longer than --time would requeue forever): a run stopped at its first step
mkdir "$TMP/np"
tiny_scene "$TMP/np/scene.json" 4
sbatch --wait --output="$TMP/np/boot.out" "$SRC/deploy/slurm/dustdem-job.sh" "$DUSTDEMD" "$TMP/np" --stop-at-step 0 \
    > /dev/null 2>&1
grep -q "stopped at step 0, where this window began: no progress, not requeued" "$TMP/np/slurm.out" ||
    fail "a window without progress: $(cat "$TMP/np/slurm.out")"
[ "$(grep -c 'Slurm job' "$TMP/np/slurm.out")" -eq 1 ] || fail "a window without progress was requeued"

# a real campaign: expand, the array over its runs.txt, the report
cat > "$TMP/camp.json" << 'J'
{ "name": "arr",
  "scene": { "setup": { "kind": "collision", "aggregate": { "radius_over_r1": 4, "filling_factor": 0.4 } } },
  "vary": { "setup.relative_velocity": [20, 60], "runs": 1 } }
J
"$DUSTDEMD" campaign expand "$TMP/camp.json" --out "$TMP/camp" > /dev/null 2> "$TMP/expand.err" ||
    fail "campaign expand: $(cat "$TMP/expand.err")"
c=$(DUSTDEMD=$DUSTDEMD sh "$SRC/deploy/slurm/campaign.sh" submit "$TMP/camp" "--output=$TMP/camp-%a.out" 2> "$TMP/submit.err") ||
    fail "campaign.sh submit (campaign): $(cat "$TMP/submit.err")"
wait_until "the campaign's array done" 120 sh -c "[ -z \"\$(squeue -h -j $c -o %i)\" ]"
sh "$SRC/deploy/slurm/campaign.sh" status "$TMP/camp" > "$TMP/cstatus.out" || fail "campaign.sh status (campaign)"
grep -q "^2 done, 0 failed, 0 not finished (of 2)" "$TMP/cstatus.out" || fail "status: $(cat "$TMP/cstatus.out")"
DUSTDEMD=$DUSTDEMD sh "$SRC/deploy/slurm/campaign.sh" report "$TMP/camp" "$TMP/report" > /dev/null 2> "$TMP/report.err" ||
    fail "campaign.sh report: $(cat "$TMP/report.err")"
[ "$(grep -c . "$TMP/report/runs.csv")" -eq 3 ] || fail "runs.csv of the report: $(cat "$TMP/report/runs.csv")"
[ -s "$TMP/report/report.md" ] || fail "the campaign report wrote no report.md"
note ok
