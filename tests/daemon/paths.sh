# paths.sh -- what a client's scene may make the server read, and how many
# particles a remnant may bring (issue 17).
#   - a job or a campaign whose scene names a file ("method": "file",
#     "path": ...; the target's or the projectile's; absolute, or relative
#     with ../ out of the job folder) is refused at submit with the field
#     named, whatever the executor: no job, no campaign, no folder;
#   - the bytes of that file never come back: not in the refusal, and not
#     from `dustdemd run --state STATE` (the server mode its Slurm jobs run),
#     which refuses "path" before reading anything (progress.json says why);
#   - `dustdemd run --state STATE` resolves a "job": ID remnant from
#     STATE/jobs/ID as the server's workers do;
#   - --max-particles holds for remnants: a collision of a finished job's
#     final state with itself (2 N) is refused at submit when the server
#     knows the source's N; when it does not yet know it (the source still
#     queued at submit, "select": "largest"), the run is refused once it has
#     read the remnant, before any step; `dustdemd run --max-particles`
#     the same.
. "$(dirname "$0")/lib.sh"

SECRET="dustdem-secret-4b1e7c"
printf '%s never to be shown\n1,2,3\n' "$SECRET" >"$TMP/secret.txt"
chmod 600 "$TMP/secret.txt"

# no_secret FILE WHAT: FILE does not hold the secret's bytes
no_secret() {
    ! grep -q "$SECRET" "$1" || fail "$2: the secret file's bytes came back: $(grep "$SECRET" "$1")"
}

# path_scene FILE WHICH PATH: a collision whose WHICH (aggregate, projectile) is read from PATH
path_scene() {
    if [ "$2" = aggregate ]; then
        agg="{ \"method\": \"file\", \"path\": \"$3\" }"
        proj=""
    else
        agg="{ \"radius_over_r1\": 4, \"filling_factor\": 0.4 }"
        proj=", \"projectile\": { \"method\": \"file\", \"path\": \"$3\" }"
    fi
    cat >"$1" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5, "aggregate": $agg$proj } }
J
}

# ---- 1. "path" refused at submit: jobs
start_daemon s --workers 1 --max-particles 80
n=0
for how in "aggregate $TMP/secret.txt" "aggregate ../../../secret.txt" "projectile $TMP/secret.txt"; do
    n=$((n + 1))
    set -- $how
    path_scene "$TMP/p$n.json" "$1" "$2"
    rc=0
    client submit "$TMP/p$n.json" --id "p$n" >"$TMP/p$n.out" 2>"$TMP/p$n.err" || rc=$?
    [ $rc -eq 3 ] || fail "a scene with $1.path $2: submit exit $rc, not 3 (refused): $(cat "$TMP/p$n.err")"
    grep -q "scene.setup.$1.path: the job server reads no file a scene names" "$TMP/p$n.err" ||
        fail "p$n refusal does not name the field: $(cat "$TMP/p$n.err")"
    no_secret "$TMP/p$n.err" "submit p$n"
    no_secret "$TMP/p$n.out" "submit p$n"
    [ ! -e "$TMP/s/jobs/p$n" ] || fail "a refused job left its folder"
done
client list --json >"$TMP/list.json" || fail "list"
[ "$(json "$TMP/list.json" 'len(r["jobs"])')" = 0 ] || fail "refused jobs are listed: $(cat "$TMP/list.json")"

# ---- 2. campaigns: refused if any run would read a file
cat >"$TMP/camp.json" <<J
{ "name": "bypath",
  "scene": { "setup": { "kind": "collision",
                        "aggregate": { "method": "file", "path": "$TMP/secret.txt" } } },
  "vary": { "setup.relative_velocity": [5, 10] } }
J
rc=0
client campaign submit "$TMP/camp.json" >"$TMP/camp.out" 2>"$TMP/camp.err" || rc=$?
[ $rc -eq 3 ] || fail "a campaign with a path: exit $rc, not 3 (refused): $(cat "$TMP/camp.err")"
grep -q "run .*: scene refused: scene.setup.aggregate.path: the job server reads no file" "$TMP/camp.err" ||
    fail "campaign refusal does not name the field: $(cat "$TMP/camp.err")"
no_secret "$TMP/camp.err" "campaign submit"
[ -z "$(ls "$TMP/s/jobs")" ] && [ -z "$(ls "$TMP/s/campaigns")" ] || fail "a refused campaign left files"
# the path varied: every run reads a file
cat >"$TMP/camp2.json" <<J
{ "name": "varied",
  "scene": { "setup": { "kind": "collision", "relative_velocity": 5,
                        "aggregate": { "method": "file" } } },
  "vary": { "setup.aggregate.path": ["../../../secret.txt", "$TMP/secret.txt"] } }
J
rc=0
client campaign submit "$TMP/camp2.json" >"$TMP/camp2.out" 2>"$TMP/camp2.err" || rc=$?
[ $rc -eq 3 ] || fail "a campaign varying the path: exit $rc, not 3 (refused): $(cat "$TMP/camp2.err")"
grep -q "scene refused: scene.setup.aggregate.path: the job server reads no file" "$TMP/camp2.err" ||
    fail "campaign (varied path) refusal: $(cat "$TMP/camp2.err")"
no_secret "$TMP/camp2.err" "campaign submit (varied path)"
[ -z "$(ls "$TMP/s/jobs")" ] && [ -z "$(ls "$TMP/s/campaigns")" ] || fail "a refused campaign left files"

# ---- 3. a remnant and --max-particles 80 (the source has 52 particles)
tiny_scene "$TMP/first.json" 4
client submit "$TMP/first.json" --id first >/dev/null 2>"$TMP/first.err" || fail "submit first: $(cat "$TMP/first.err")"
client watch first --interval 0.2 >/dev/null 2>&1 || fail "watch first: exit $?"
client result first --json >"$TMP/first_result.json" || fail "result first"
nfirst=$(json "$TMP/first_result.json" 'r["n_total"]')
[ "$nfirst" -le 80 ] && [ $((2 * nfirst)) -gt 80 ] || fail "the source has $nfirst particles: not in (40, 80]"
cat >"$TMP/double.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "job": "first" } },
  "stop": { "max_time": 3e-9 } }
J
rc=0
client submit "$TMP/double.json" --id double >/dev/null 2>"$TMP/double.err" || rc=$?
[ $rc -eq 3 ] || fail "a remnant of $((2 * nfirst)) particles (max-particles 80): submit exit $rc: $(cat "$TMP/double.err")"
grep -q "about $((2 * nfirst)) particles, more than this daemon's limit of 80 (max-particles)" "$TMP/double.err" ||
    fail "double: $(cat "$TMP/double.err")"
[ ! -e "$TMP/s/jobs/double" ] || fail "a refused remnant left its folder"

# the source unknown at submit: "later" is queued behind "blocker" (one
# worker), "late" names it while it is queued, so its N is known only when
# "late" runs -- after "later" is done
tiny_scene "$TMP/blocker.json" 4 1
client submit "$TMP/blocker.json" --id blocker >/dev/null 2>&1 || fail "submit blocker"
sed 's/"seed": 3/"seed": 5/' "$TMP/first.json" >"$TMP/later.json"
client submit "$TMP/later.json" --id later >/dev/null 2>&1 || fail "submit later"
sed 's/"job": "first"/"job": "later", "select": "largest"/' "$TMP/double.json" >"$TMP/late.json"
client submit "$TMP/late.json" --id late >/dev/null 2>"$TMP/late.err" || fail "submit late: $(cat "$TMP/late.err")"
client cancel blocker >/dev/null 2>&1 || fail "cancel blocker"
client watch late --interval 0.2 >/dev/null 2>&1 && fail "a remnant beyond max-particles ran"
client status later --json >"$TMP/later.st" || fail "status later"
[ "$(json "$TMP/later.st" 'r["jobs"][0]["state"]')" = done ] || fail "later: $(cat "$TMP/later.st")"
client status late --json >"$TMP/late.st" || fail "status late"
json "$TMP/late.st" 'r["jobs"][0]["state"] + " " + r["jobs"][0]["message"]' |
    grep -q "^failed .*particles once its aggregates are built, more than the limit of 80 (max-particles); nothing was simulated" ||
    fail "late: $(cat "$TMP/late.st")"
[ "$(json "$TMP/late.st" 'r["jobs"][0]["step"]')" = 0 ] || fail "late took steps: $(cat "$TMP/late.st")"
[ ! -e "$TMP/s/jobs/late/result.json" ] || fail "late has a result"
stop_daemon s

# ---- 4. dustdemd run --state: the server mode of the Slurm jobs
# a "job" remnant, resolved from STATE/jobs/ID
"$DUSTDEMD" run "$TMP/double.json" --out "$TMP/manual" --state "$TMP/s" --quiet >/dev/null 2>"$TMP/manual.err" ||
    fail "dustdemd run --state of a remnant: $(cat "$TMP/manual.err")"
[ "$(json "$TMP/manual/result.json" 'r["n_total"]')" = $((2 * nfirst)) ] ||
    fail "the remnant run has $(json "$TMP/manual/result.json" 'r["n_total"]') particles, not $((2 * nfirst))"
# and its N against --max-particles, before anything is written
rc=0
"$DUSTDEMD" run "$TMP/double.json" --out "$TMP/capped" --state "$TMP/s" --max-particles 80 --quiet >/dev/null 2>"$TMP/capped.err" || rc=$?
[ $rc -eq 2 ] || fail "dustdemd run --max-particles 80 of $((2 * nfirst)) particles: exit $rc, not 2"
grep -q "the scene has $((2 * nfirst)) particles once its aggregates are built, more than the limit of 80" "$TMP/capped.err" ||
    fail "capped: $(cat "$TMP/capped.err")"
[ ! -e "$TMP/capped" ] || fail "a refused run wrote its folder"
# "path" refused without a byte read, as a batch run in a job folder would be
dd=$(cd "$(dirname "$DUSTDEMD")" && pwd)/$(basename "$DUSTDEMD")
for p in "$TMP/secret.txt" ../../../secret.txt; do
    rm -rf "$TMP/s/jobs/manual"
    mkdir -p "$TMP/s/jobs/manual"
    path_scene "$TMP/s/jobs/manual/scene.json" aggregate "$p"
    rc=0
    (cd "$TMP/s/jobs/manual" && "$dd" run scene.json --out "$(pwd)" --resume-or-start --state "$TMP/s" \
        --quiet >"$TMP/run.out" 2>"$TMP/run.err") || rc=$?
    [ $rc -eq 2 ] || fail "dustdemd run --state with a path ($p): exit $rc, not 2: $(cat "$TMP/run.err")"
    json "$TMP/s/jobs/manual/progress.json" 'r["state"] + " " + r["message"]' >"$TMP/run.msg" ||
        fail "no progress.json from the refused batch run"
    grep -q "^failed .*scene.setup.aggregate.path: the job server reads no file a scene names" "$TMP/run.msg" ||
        fail "run --state ($p): $(cat "$TMP/run.msg")"
    for f in "$TMP/run.out" "$TMP/run.err" "$TMP/s/jobs/manual/progress.json"; do
        no_secret "$f" "dustdemd run --state ($p)"
    done
done
note "ok (paths refused at submit and by run --state; remnant of 2 x $nfirst refused at submit and at run time)"
