# diagnostics.sh -- the job server's workers write DIR/diagnostics.csv
# (docs/diagnostics.md) as `dustdemd run` does, byte for byte, also for a
# job whose daemon was killed (SIGKILL) after rows past its last checkpoint
# were written: the restarted daemon resumes the job from that checkpoint,
# drops those rows and writes them again.  `dustdem result ID --diagnostics`
# prints the file; a job without one (a pair: off by default) exits 3.
# `dustdem plot ID --out DIR` draws the figures of `dustdemd plot` from the
# same data; without diagnostics it exits 3, without --out 2.
. "$(dirname "$0")/lib.sh"

cat >"$TMP/scene.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5, "seed": 3,
             "aggregate": { "radius_over_r1": 4, "filling_factor": 0.4 } },
  "stop": { "when_decided": false, "max_time": 2e-7 }, "checkpoint": { "every_steps": 500 },
  "diagnostics": { "every_steps": 100 } }
J
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/ref" --quiet >/dev/null 2>&1 || fail "dustdemd run failed"
[ -f "$TMP/ref/diagnostics.csv" ] || fail "dustdemd run wrote no diagnostics.csv"

DUSTDEM_HOLD=job-k/step:1200 start_daemon s --checkpoint-every 0
id=$(client submit "$TMP/scene.json" --id job-k 2>/dev/null | head -n 1)
[ "$id" = job-k ] || fail "submit gave '$id'"
d=$(job_dir "$id")
await_hold "$d" step:1200
tail -n 1 "$d/diagnostics.csv" | grep -q '^1200,' || fail "held at 1200: last row $(tail -n 1 "$d/diagnostics.csv")"
kill -KILL "$PID_s"
wait "$PID_s" 2>/dev/null
rm -f "$d/hold.step-1200"
start_daemon s --checkpoint-every 0
wait_for "$id" 'j["state"] in ("done", "failed", "cancelled")' 300
client status "$id" --json >"$TMP/after.json"
[ "$(json "$TMP/after.json" '(lambda j: (j["state"], j["resumed_step"]))(r["jobs"][0])')" = "('done', 1000)" ] ||
    fail "the job did not finish resumed from step 1000: $(cat "$TMP/after.json")"
cmp "$TMP/ref/diagnostics.csv" "$d/diagnostics.csv" ||
    fail "the job's diagnostics.csv differs from dustdemd run's"
client result "$id" --diagnostics >"$TMP/served.csv" || fail "result --diagnostics failed"
cmp "$TMP/ref/diagnostics.csv" "$TMP/served.csv" || fail "result --diagnostics does not print the job's diagnostics.csv"
client result "$id" --json >"$TMP/served.json" || fail "result --json failed"
# dustdem plot: the figures of the job, from the same data as dustdemd plot of the reference run
client plot "$id" --out "$TMP/cplot" >"$TMP/cplot.out" 2>"$TMP/cplot.err" || fail "dustdem plot: $(cat "$TMP/cplot.err")"
"$DUSTDEMD" plot "$TMP/ref" --out "$TMP/dplot" >/dev/null 2>&1 || fail "dustdemd plot failed"
for f in energy.png compression.png coordination.png; do [ -s "$TMP/cplot/$f" ] || fail "dustdem plot wrote no $f"; done
cmp "$TMP/cplot/diagnostics.dat" "$TMP/dplot/diagnostics.dat" || fail "dustdem plot and dustdemd plot drew other data"
grep -q '"diagnostics"' "$TMP/served.json" && fail "result --json carries diagnostics it did not ask for"
# a pair scene: diagnostics off by default, no file
echo '{ "setup": { "kind": "pair", "relative_velocity": 1 } }' >"$TMP/pair.json"
pid2=$(client submit "$TMP/pair.json" --id pair-1 2>/dev/null | head -n 1)
[ "$pid2" = pair-1 ] || fail "submit pair gave '$pid2'"
wait_for pair-1 'j["state"] in ("done", "failed", "cancelled")' 300
[ ! -e "$(job_dir pair-1)/diagnostics.csv" ] || fail "a pair wrote diagnostics.csv (off by default)"
rc=0
client result pair-1 --diagnostics >"$TMP/none.csv" 2>"$TMP/none.err" || rc=$?
[ $rc -eq 3 ] || fail "result --diagnostics of a job without them: exit $rc, expected 3"
grep -q "no diagnostics.csv" "$TMP/none.err" || fail "no diagnostics: $(cat "$TMP/none.err")"
rc=0
client plot pair-1 --out "$TMP/pplot" >/dev/null 2>"$TMP/pnone.err" || rc=$?
[ $rc -eq 3 ] || fail "plot of a job without diagnostics: exit $rc, expected 3"
grep -q "no diagnostics.csv" "$TMP/pnone.err" || fail "plot, no diagnostics: $(cat "$TMP/pnone.err")"
rc=0
client plot "$id" >/dev/null 2>"$TMP/pout.err" || rc=$?
[ $rc -eq 2 ] || fail "plot without --out: exit $rc, expected 2"
grep -q -- "--out" "$TMP/pout.err" || fail "plot without --out: $(cat "$TMP/pout.err")"
stop_daemon s
note "result --diagnostics prints the file, plot draws it; a pair has none (exit 3)"
note "killed after rows past its checkpoint, resumed: diagnostics.csv byte-equal to dustdemd run's"
note ok
