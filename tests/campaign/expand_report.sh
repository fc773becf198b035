# expand_report.sh -- campaigns without a daemon: `dustdemd campaign expand`
# writes one runnable scene per run and refuses bad files (unknown path,
# empty list, a point that makes an invalid scene, 10^6 points) with the
# field named and nothing written; expanding again changes nothing, another
# campaign into the same folder is refused; `dustdemd campaign report`
# builds the report from the result.json files it finds -- partial (the
# unfinished runs counted and left out) and complete -- and every number in
# it is recomputed by check_report.py (check_watch.py: the maximum compression
# length and energy partition columns from each run's diagnostics.csv); without gnuplot the tables are still
# written (exit 1); a result copied into the wrong run's folder is refused.
. "$(dirname "$0")/lib.sh"

# ---- bad files: refused, the field named, nothing written
base='"scene": {"setup": {"kind": "collision", "aggregate": {"filling_factor": 0.4}}}'
printf '{"name": "b1", %s, "vary": {"setup.aggregate.radius": [5]}}' "$base" >"$TMP/b1.json"
printf '{"name": "b2", %s, "vary": {"setup.aggregate.radius_over_r1": [], "setup.relative_velocity": [5]}}' "$base" >"$TMP/b2.json"
printf '{"name": "b3", %s, "vary": {"setup.aggregate.radius_over_r1": [5, 500], "setup.relative_velocity": [5]}}' "$base" >"$TMP/b3.json"
printf '{"name": "b4", %s, "vary": {"setup.aggregate.radius_over_r1": {"from": 2, "to": 9, "count": 1000}, "setup.relative_velocity": {"log10_from": 0, "log10_to": 2, "count": 1000}}}' "$base" >"$TMP/b4.json"
expect_refused "unknown path" "campaign.vary: 'setup.aggregate.radius' is not a scene key" \
    "$DUSTDEMD" campaign expand "$TMP/b1.json" --out "$TMP/x1"
expect_refused "empty list" "campaign.vary.setup.aggregate.radius_over_r1 is an empty list" \
    "$DUSTDEMD" campaign expand "$TMP/b2.json" --out "$TMP/x2"
expect_refused "invalid point" "scene.setup.aggregate.radius_over_r1 must be in [1, 200], got 500" \
    "$DUSTDEMD" campaign expand "$TMP/b3.json" --out "$TMP/x3"
expect_refused "10^6 points" "1000000 points x 1 runs = 1000000 runs, more than the limit of 10000" \
    "$DUSTDEMD" campaign expand "$TMP/b4.json" --out "$TMP/x4"
for d in x1 x2 x3 x4; do [ ! -e "$TMP/$d" ] || fail "a refused campaign created $d"; done

# ---- expand; again; another campaign into the same folder
"$DUSTDEMD" campaign expand "$HERE/tiny.json" --out "$TMP/exp" >"$TMP/expand.out" 2>&1 || fail "expand: $(cat "$TMP/expand.out")"
[ "$(wc -l <"$TMP/exp/runs.txt")" -eq 8 ] || fail "runs.txt does not list 8 runs"
[ "$(head -n 1 "$TMP/exp/runs.txt")" = tiny-p0-r1 ] || fail "first run id: $(head -n 1 "$TMP/exp/runs.txt")"
cmp -s "$HERE/tiny.json" "$TMP/exp/campaign.json" || fail "campaign.json is not the file as given"
python3 - "$TMP/exp" <<'PY' || fail "the expanded scenes are wrong"
import json, os, sys
d = sys.argv[1]
ids = open(os.path.join(d, "runs.txt")).read().split()
seeds = set()
for i, rid in enumerate(ids):
    s = json.load(open(os.path.join(d, rid, "scene.json")))["setup"]
    p, k = divmod(i, 2)
    assert (s["aggregate"]["radius_over_r1"], s["relative_velocity"]) == ([5, 5, 6, 6][p], [40, 100, 40, 100][p]), rid
    assert rid == "tiny-p%d-r%d" % (p, k + 1), rid
    seeds.add(s["seed"])
assert len(seeds) == 8, "seeds repeat"
PY
find "$TMP/exp" -type f -exec cksum {} + | sort >"$TMP/sums1"
"$DUSTDEMD" campaign expand "$HERE/tiny.json" --out "$TMP/exp" >/dev/null 2>&1 || fail "expanding again failed"
sed 's/"runs": 2/"runs": 3/' "$HERE/tiny.json" >"$TMP/tiny3.json"
expect_refused "another campaign in the folder" "holds another campaign ('tiny')" \
    "$DUSTDEMD" campaign expand "$TMP/tiny3.json" --out "$TMP/exp"
find "$TMP/exp" -type f -exec cksum {} + | sort >"$TMP/sums2"
cmp -s "$TMP/sums1" "$TMP/sums2" || fail "expanding again or refusing changed files"

# ---- a partial report: 3 runs done
run_expanded "$TMP/exp" tiny-p0-r1 tiny-p1-r2 tiny-p3-r1
"$DUSTDEMD" campaign report "$TMP/exp" --out "$TMP/rep1" >"$TMP/rep1.out" 2>&1 || fail "partial report: $(cat "$TMP/rep1.out")"
grep -q "3 of 8 runs finished" "$TMP/rep1.out" || fail "partial report: $(cat "$TMP/rep1.out")"
grep -q "5 not finished and left out of the statistics (5 pending)" "$TMP/rep1/report.md" ||
    fail "report.md does not count the unfinished runs"
grep -q "| (pending) |" "$TMP/rep1/report.md" || fail "report.md does not show unfinished runs as such"
python3 "$HERE/check_report.py" "$TMP/rep1" "$TMP/exp" || fail "partial report"
python3 "$HERE/check_watch.py" "$TMP/rep1" "$TMP/exp" >/dev/null || fail "partial report: the diagnostics columns"

# ---- the whole campaign
run_expanded "$TMP/exp"
"$DUSTDEMD" campaign report "$TMP/exp" --out "$TMP/rep" >"$TMP/rep.out" 2>&1 || fail "report: $(cat "$TMP/rep.out")"
python3 "$HERE/check_report.py" "$TMP/rep" "$TMP/exp" || fail "report"
python3 "$HERE/check_watch.py" "$TMP/rep" "$TMP/exp" >/dev/null || fail "report: the diagnostics columns"
"$DUSTDEMD" campaign report "$TMP/exp" --out "$TMP/rep-again" >/dev/null 2>&1 || fail "second report"
cmp -s "$TMP/rep/runs.csv" "$TMP/rep-again/runs.csv" || fail "two reports of the same runs differ"

# ---- dustdemd run --keep-finished snapshot: the final state, no checkpoint;
#      --resume-or-start of a finished run (no checkpoints left) does nothing
cp -r "$TMP/exp/tiny-p0-r1" "$TMP/keep"
rm -f "$TMP/keep"/checkpoint-*.h5 "$TMP/keep/result.json"
"$DUSTDEMD" run "$TMP/keep/scene.json" --out "$TMP/keep" --keep-finished snapshot --quiet >/dev/null 2>&1 ||
    fail "run --keep-finished snapshot"
! ls "$TMP/keep"/checkpoint-*.h5 >/dev/null 2>&1 || fail "--keep-finished snapshot kept checkpoints"
[ -s "$TMP/keep/snapshots.xmf" ] || fail "--keep-finished snapshot: no snapshots.xmf"
same_result "$TMP/keep/result.json" "$TMP/exp/tiny-p0-r1/result.json"
cp "$TMP/keep/result.json" "$TMP/keep-result.json"
"$DUSTDEMD" run "$TMP/keep/scene.json" --out "$TMP/keep" --resume-or-start >"$TMP/again.out" 2>&1 || fail "rerun"
grep -q "holds the result of this scene already" "$TMP/again.out" || fail "rerun: $(cat "$TMP/again.out")"
cmp -s "$TMP/keep/result.json" "$TMP/keep-result.json" || fail "a rerun of a finished run rewrote its result"
expect_refused "--keep-finished x" "--keep-finished must be snapshot, checkpoint or all" \
    "$DUSTDEMD" run "$TMP/keep/scene.json" --out "$TMP/keep2" --keep-finished x

# ---- without gnuplot: the tables, exit 1, the reason
rc=0
PATH=/nonexistent "$DUSTDEMD" campaign report "$TMP/exp" --out "$TMP/rep-noplot" >"$TMP/np.out" 2>"$TMP/np.err" || rc=$?
[ $rc -eq 1 ] || fail "without gnuplot: exit $rc, expected 1"
grep -q "gnuplot" "$TMP/np.err" || fail "without gnuplot: $(cat "$TMP/np.err")"
cmp -s "$TMP/rep/runs.csv" "$TMP/rep-noplot/runs.csv" || fail "without gnuplot the tables differ"
grep -q "Not drawn" "$TMP/rep-noplot/report.md" || fail "report.md does not say the figures were not drawn"
[ ! -e "$TMP/rep-noplot/f_gro_vs_v.png" ] || fail "a figure without gnuplot"

# ---- results written before a scene key existed (their scene echo lacks it; here setup.*.cut and
#      setup.*.lattice, whose defaults "centre" and "fcc" are what they ran): still this campaign's
#      runs, the same report
cp -r "$TMP/exp" "$TMP/older"
python3 - "$TMP/older" <<'PY' || fail "could not strip the cut and lattice keys"
import glob, json, sys
n = 0
for f in glob.glob(sys.argv[1] + "/*/result.json"):
    d = json.load(open(f))
    for side in ("aggregate", "projectile"):
        for key in ("cut", "lattice"):
            n += d["scene"]["setup"].get(side, {}).pop(key, None) is not None
    json.dump(d, open(f, "w"), indent=1)
sys.exit(0 if n > 0 else 1)
PY
"$DUSTDEMD" campaign report "$TMP/older" --out "$TMP/rep-older" --no-figures >"$TMP/older.out" 2>&1 ||
    fail "results without a key added later: $(cat "$TMP/older.out")"
cmp -s "$TMP/rep/runs.csv" "$TMP/rep-older/runs.csv" || fail "results without a key added later: another runs.csv"

# ---- a result in the wrong run's folder
cp -r "$TMP/exp" "$TMP/mixed"
cp "$TMP/mixed/tiny-p0-r1/result.json" "$TMP/mixed/tiny-p0-r2/result.json"
expect_refused "a result of another run" "run tiny-p0-r2: its result.json is the result of another scene" \
    "$DUSTDEMD" campaign report "$TMP/mixed" --out "$TMP/rep-mixed"
[ ! -e "$TMP/rep-mixed" ] || fail "a refused report wrote files"
note ok
