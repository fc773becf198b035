# search_offline.sh -- a threshold search without a server: `dustdemd
# campaign next` rounds over the folders of tests/campaign/search.json.
# Outcomes are known: each run is a real (sub-second) `dustdemd run`, whose
# result.json then gets the outcome of a fixed rule (sticking below
# phi = 0.33 for R = 5, 0.36 for R = 6), so the search is deterministic and
# its scenes can be compared across drives:
#   - grid campaigns refused by next, search campaigns by expand;
#   - drive A (every new run finished each round) and drive B (one run at a
#     time, the newest pending first, next called after each) choose the same
#     slots with the same scenes; drive C, whose pending folders are deleted
#     mid-search (only finished runs kept), too;
#   - next again after the end writes nothing and says done;
#   - a void marker finishes a slot without an outcome;
#   - a scene that is not its slot's, a result copied into another slot, a
#     gap in the chosen slots: refused, exit 2, nothing written;
#   - `campaign report` of the search: threshold.csv, pooled.csv and runs.csv
#     recomputed by check_search.py; the figures drawn.
. "$(dirname "$0")/lib.sh"

cp "$HERE/search.json" "$TMP/s.json"
CACHE=$TMP/cache
mkdir -p "$CACHE"

expect_refused "next of a grid campaign" "is not a threshold search" \
    "$DUSTDEMD" campaign next "$HERE/tiny.json" --runs "$TMP/g"
expect_refused "expand of a search" "is a threshold search" \
    "$DUSTDEMD" campaign expand "$TMP/s.json" --out "$TMP/e"
expect_refused "next without --runs" "usage" "$DUSTDEMD" campaign next "$TMP/s.json"
[ ! -e "$TMP/g" ] && [ ! -e "$TMP/e" ] || fail "a refused command wrote a folder"

# finish DIR ID: the run's result with the rule's outcome (one real run per distinct scene)
finish() {
    key=$(cksum <"$1/$2/scene.json" | tr ' ' _)
    if [ ! -f "$CACHE/$key" ]; then
        "$DUSTDEMD" run "$1/$2/scene.json" --out "$TMP/run-$key" --quiet >/dev/null 2>"$TMP/run.err" ||
            fail "dustdemd run of $2: $(cat "$TMP/run.err")"
        python3 - "$TMP/run-$key/result.json" "$CACHE/$key" <<'PY' || fail "faking the outcome of $2"
import json, sys
r = json.load(open(sys.argv[1]))
a = r["scene"]["setup"]["aggregate"]
edge = {5: 0.33, 6: 0.36}[a["radius_over_r1"]]
r["outcome"] = "sticking" if a["filling_factor"] < edge else "bouncing"
json.dump(r, open(sys.argv[2], "w"), indent=1)
PY
    fi
    cp "$CACHE/$key" "$1/$2/result.json"
}

next_round() {
    "$DUSTDEMD" campaign next "$TMP/s.json" --runs "$1" >"$TMP/next.out" 2>&1 || fail "next: $(cat "$TMP/next.out")"
}

# the chosen slots of a folder: "id x" lines
chosen() {
    python3 - "$1" <<'PY'
import json, os, sys
d = sys.argv[1]
for rid in sorted(os.listdir(d)):
    p = os.path.join(d, rid, "scene.json")
    if os.path.exists(p):
        print(rid, repr(json.load(open(p))["setup"]["aggregate"]["filling_factor"]))
PY
}

# ---- drive A: each round finishes all new runs
rounds=0
while :; do
    next_round "$TMP/A"
    grep -q "search done" "$TMP/next.out" && break
    rounds=$((rounds + 1))
    [ "$rounds" -le 20 ] || fail "drive A does not end: $(cat "$TMP/next.out")"
    [ -s "$TMP/A/next.txt" ] || fail "drive A: nothing new and not done: $(cat "$TMP/next.out")"
    for id in $(cat "$TMP/A/next.txt"); do finish "$TMP/A" "$id"; done
done
chosen "$TMP/A" >"$TMP/A.lst"
note "drive A: $rounds rounds, $(wc -l <"$TMP/A.lst") runs"
[ "$(wc -l <"$TMP/A.lst")" -ge 8 ] || fail "drive A made too few runs: $(cat "$TMP/A.lst")"
grep -q "stopped (" "$TMP/next.out" || fail "the final next does not say why each group stopped: $(cat "$TMP/next.out")"

# ---- again: done, nothing written
find "$TMP/A" -type f ! -name next.txt -exec cksum {} + | sort >"$TMP/sumA1"
next_round "$TMP/A"
grep -q "search done" "$TMP/next.out" || fail "next after the end: $(cat "$TMP/next.out")"
[ ! -s "$TMP/A/next.txt" ] || fail "next after the end chose runs"
find "$TMP/A" -type f ! -name next.txt -exec cksum {} + | sort >"$TMP/sumA2"
cmp -s "$TMP/sumA1" "$TMP/sumA2" || fail "next after the end changed files"

# ---- drive B: one run at a time, the newest pending first
steps=0
while :; do
    next_round "$TMP/B"
    grep -q "search done" "$TMP/next.out" && break
    steps=$((steps + 1))
    [ "$steps" -le 60 ] || fail "drive B does not end"
    pend=$(cd "$TMP/B" && for d in srch-*; do [ -f "$d/result.json" ] || echo "$d"; done | sort -t r -k 3 -n | tail -n 1)
    [ -n "$pend" ] || fail "drive B: nothing pending and not done: $(cat "$TMP/next.out")"
    finish "$TMP/B" "$pend"
done
chosen "$TMP/B" >"$TMP/B.lst"
cmp -s "$TMP/A.lst" "$TMP/B.lst" || fail "another finish order chose other runs: $(diff "$TMP/A.lst" "$TMP/B.lst")"

# ---- drive C: after two rounds the pending folders are lost; the search goes on as before
next_round "$TMP/C"
for id in $(cat "$TMP/C/next.txt"); do finish "$TMP/C" "$id"; done
next_round "$TMP/C"
lost=$(cat "$TMP/C/next.txt")
[ -n "$lost" ] || fail "drive C: no pending runs to lose"
for id in $lost; do rm -r "${TMP:?}/C/$id"; done
next_round "$TMP/C"
[ "$(cat "$TMP/C/next.txt")" = "$lost" ] || fail "the lost runs were not chosen again: $(cat "$TMP/C/next.txt") vs $lost"
while :; do
    grep -q "search done" "$TMP/next.out" && break
    for id in $(cat "$TMP/C/next.txt"); do finish "$TMP/C" "$id"; done
    next_round "$TMP/C"
done
chosen "$TMP/C" >"$TMP/C.lst"
cmp -s "$TMP/A.lst" "$TMP/C.lst" || fail "a search resumed from its finished runs chose other runs"

# ---- void: a slot given up on is finished without an outcome
next_round "$TMP/V"
first=$(head -n 1 "$TMP/V/next.txt")
: >"$TMP/V/$first/void"
next_round "$TMP/V"
[ "$(cat "$TMP/V/next.txt")" = srch-p0-r3 ] || fail "a void slot 1 did not release slot 3 (batch 2): $(cat "$TMP/V/next.txt")"
grep -q "group p0 (.*): 3 runs, 1 finished" "$TMP/next.out" || fail "the void slot is not finished: $(cat "$TMP/next.out")"
[ "$first" = srch-p0-r1 ] || fail "first new slot: $first"
: >"$TMP/V/srch-p0-r2/void"
next_round "$TMP/V"
[ "$(cat "$TMP/V/next.txt")" = srch-p0-r4 ] || fail "a void slot 2 did not release slot 4: $(cat "$TMP/V/next.txt")"

# ---- contradictions: refused, nothing written
cp -r "$TMP/A" "$TMP/X"
find "$TMP/X" -type f -exec cksum {} + | sort >"$TMP/sumX1"
sed 's/"seed":\t*[0-9]*/"seed": 12345/' "$TMP/A/srch-p0-r3/scene.json" >"$TMP/X/srch-p0-r3/scene.json"
expect_refused "another scene in a slot" "is not the scene of search slot srch-p0-r3" \
    "$DUSTDEMD" campaign next "$TMP/s.json" --runs "$TMP/X"
cp "$TMP/A/srch-p0-r3/scene.json" "$TMP/X/srch-p0-r3/scene.json"
cp "$TMP/A/srch-p0-r2/result.json" "$TMP/X/srch-p0-r3/result.json"
expect_refused "a result in another slot" "srch-p0-r3/result.json" \
    "$DUSTDEMD" campaign next "$TMP/s.json" --runs "$TMP/X"
cp "$TMP/A/srch-p0-r3/result.json" "$TMP/X/srch-p0-r3/result.json"
mv "$TMP/X/srch-p0-r2" "$TMP/X2"
expect_refused "a gap" "slot srch-p0-r3 has a scene or result but slot srch-p0-r2 has none" \
    "$DUSTDEMD" campaign next "$TMP/s.json" --runs "$TMP/X"
mv "$TMP/X2" "$TMP/X/srch-p0-r2"
find "$TMP/X" -type f -exec cksum {} + | sort >"$TMP/sumX2"
cmp -s "$TMP/sumX1" "$TMP/sumX2" || fail "a refused next changed files"
sed 's/"budget": 8/"budget": 9/' "$TMP/s.json" >"$TMP/s9.json"
expect_refused "another campaign in the folder" "holds another campaign" \
    "$DUSTDEMD" campaign next "$TMP/s9.json" --runs "$TMP/X"

# ---- the report, recomputed
"$DUSTDEMD" campaign report "$TMP/A" --out "$TMP/rep" >"$TMP/rep.out" 2>&1 || fail "report: $(cat "$TMP/rep.out")"
for f in threshold.csv pooled.csv runs.csv report.md search_p0.png search_p1.png threshold.png; do
    [ -s "$TMP/rep/$f" ] || fail "the report has no $f"
done
python3 "$HERE/check_search.py" "$TMP/s.json" "$TMP/A" "$TMP/rep" || fail "the report's numbers are not the recomputed ones"
grep -q "Pooled fit x_c = a + b ln(g / g_ref)" "$TMP/rep/report.md" || fail "report.md has no pooled fit"
# a partial report (drive V: two void slots, the rest pending or unchosen, nothing finished), without figures
"$DUSTDEMD" campaign report "$TMP/V" --out "$TMP/repV" --no-figures >"$TMP/repV.out" 2>&1 ||
    fail "partial report: $(cat "$TMP/repV.out")"
python3 "$HERE/check_search.py" "$TMP/s.json" "$TMP/V" "$TMP/repV" || fail "the partial report's numbers"

# ---- bench/search_run.sh: the same rounds driven to the end (a real, tiny search: pairs)
bd=$(dirname "$(dirname "$DUSTDEMD")")
bash "$SRC/bench/search_run.sh" "$SRC/examples/campaigns/pair-stick-search.json" "$TMP/P" --jobs 2 --build "$bd" \
    >"$TMP/P.out" 2>&1 || fail "search_run: $(tail -5 "$TMP/P.out")"
grep -q "search done" "$TMP/P/next.log" || fail "search_run stopped before the search was done"
[ "$(grep -c '^p[01],' "$TMP/P-report/threshold.csv")" = 2 ] || fail "search_run: no report of both groups"
n1=$(ls -d "$TMP"/P/pair-stick-p*-r*/ | wc -l)
[ "$n1" -ge 32 ] || fail "search_run: $n1 runs, fewer than min_runs (16) per group"
bash "$SRC/bench/search_run.sh" "$SRC/examples/campaigns/pair-stick-search.json" "$TMP/P" --build "$bd" \
    >"$TMP/P2.out" 2>&1 || fail "search_run again: $(tail -5 "$TMP/P2.out")"
[ "$(ls -d "$TMP"/P/pair-stick-p*-r*/ | wc -l)" = "$n1" ] || fail "search_run again ran new slots"
note "search_offline: passed"
