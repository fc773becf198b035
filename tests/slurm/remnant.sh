# remnant.sh -- "job" remnants and "path" scenes under --executor slurm
# (issue 17):
#   - a finished job's final state collided again ("method": "file",
#     "job": ID) runs to done through Slurm, as with the local workers: the
#     job script's `dustdemd run` gets --state (the server's state folder)
#     and resolves the id there; the remnant has exactly ID's N_lar;
#   - a scene naming a file ("path") is refused at submit, the field named,
#     nothing created, and not one byte of the file comes back;
#   - a job the server holds from before (its folder written by an older
#     server that took such scenes; recovered at start) fails in its Slurm
#     job without reading the file: the run refuses "path" in server mode,
#     and neither its message nor the job's status quotes the file;
#   - --max-particles reaches the run: a remnant collided with itself beyond
#     the limit (a recovered job, never checked at submit) fails in its
#     Slurm job before any step.
. "$(dirname "$0")/lib.sh"

SECRET="dustdem-secret-81d0aa"
printf '%s never to be shown\n1,2,3\n' "$SECRET" > "$TMP/secret.txt"
chmod 600 "$TMP/secret.txt"

# a job folder as an older server left it: a queued job reading ../../../secret.txt
mkdir -p "$TMP/s/jobs/legacy"
cat > "$TMP/s/jobs/legacy/scene.json" << 'J'
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "path": "../../../secret.txt" } } }
J

tiny_scene "$TMP/first.json" 4
start_slurm_daemon s --max-particles 80

# -- the legacy job: refused by the run in server mode, no byte of the file shown
wait_for legacy 'j["state"] == "failed"' 120
client status legacy --json > "$TMP/legacy.st" || fail "status legacy"
json "$TMP/legacy.st" 'r["jobs"][0]["message"]' |
    grep -q "scene.setup.aggregate.path: the job server reads no file a scene names.*(dustdemd run exit 2 in Slurm job" ||
    fail "legacy: $(cat "$TMP/legacy.st")"
for f in "$TMP/legacy.st" "$TMP/s/jobs/legacy/progress.json" "$TMP/s/jobs/legacy/status.json" "$TMP/s/jobs/legacy/slurm.out" "$TMP/s.log"; do
    ! grep -q "$SECRET" "$f" || fail "$f holds the secret file's bytes"
done
note "a recovered job naming a file failed in its Slurm job without reading it"

# -- a new scene naming a file: refused at submit
cat > "$TMP/path.json" << J
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "path": "$TMP/secret.txt" } } }
J
rc=0
client submit "$TMP/path.json" --id bypath > "$TMP/bypath.out" 2> "$TMP/bypath.err" || rc=$?
[ $rc -eq 3 ] || fail "a scene with a path: submit exit $rc, not 3: $(cat "$TMP/bypath.err")"
grep -q "scene.setup.aggregate.path: the job server reads no file a scene names" "$TMP/bypath.err" ||
    fail "bypath: $(cat "$TMP/bypath.err")"
! grep -q "$SECRET" "$TMP/bypath.err" "$TMP/bypath.out" || fail "the refusal quotes the file"
[ ! -e "$TMP/s/jobs/bypath" ] || fail "a refused scene left a job folder"

# -- a remnant through Slurm
client submit "$TMP/first.json" --id first > /dev/null 2> "$TMP/first.err" || fail "submit first: $(cat "$TMP/first.err")"
wait_for first 'j["state"] == "done"' 120
client result first --json > "$TMP/first_result.json" || fail "result first"
nlar=$(json "$TMP/first_result.json" 'r["n_largest"]')
cat > "$TMP/again.json" << 'J'
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "job": "first", "select": "largest" },
             "projectile": { "method": "bpca", "n_particles": 20 } },
  "stop": { "max_time": 3e-9 } }
J
client submit "$TMP/again.json" --id again > /dev/null 2> "$TMP/again.err" || fail "submit again: $(cat "$TMP/again.err")"
wait_for again 'j["state"] in ("done", "failed")' 120
client status again --json > "$TMP/again.st" || fail "status again"
[ "$(json "$TMP/again.st" 'r["jobs"][0]["state"]')" = done ] || fail "the remnant job: $(cat "$TMP/again.st")"
client result again --json > "$TMP/again_result.json" || fail "result again"
[ "$(json "$TMP/again_result.json" 'r["aggregates"][0]["n"]')" = "$nlar" ] ||
    fail "the remnant has $(json "$TMP/again_result.json" 'r["aggregates"][0]["n"]') particles, N_lar of first was $nlar"
[ "$(json "$TMP/again_result.json" 'r["aggregates"][0]["job"]')" = first ] || fail "the result does not name its source"
s_again=$(sid again)
[ "$(sq_state "$s_again")" = COMPLETED ] || fail "Slurm job $s_again is $(sq_state "$s_again")"
note "remnant of job first (N_lar $nlar) collided again in Slurm job $s_again"

# -- --max-particles in the run: a job folder (as an older server, which
# counted a remnant as 0 particles, accepted it) colliding first's final
# state with itself, 2 x $nlar > 80, recovered when the daemon starts again
stop_daemon s
mkdir -p "$TMP/s/jobs/double"
cat > "$TMP/s/jobs/double/scene.json" << 'J'
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "job": "first" } },
  "stop": { "max_time": 3e-9 } }
J
start_slurm_daemon s --max-particles 80
wait_for double 'j["state"] in ("done", "failed")' 120
client status double --json > "$TMP/double.st" || fail "status double"
json "$TMP/double.st" 'r["jobs"][0]["state"] + " " + r["jobs"][0]["message"]' |
    grep -q "^failed .*the scene has $((2 * nlar)) particles once its aggregates are built, more than the limit of 80 (max-particles).*(dustdemd run exit 2 in Slurm job" ||
    fail "double: $(cat "$TMP/double.st")"
[ ! -e "$TMP/s/jobs/double/result.json" ] || fail "double has a result"
! ls "$TMP/s/jobs/double/"checkpoint-*.h5 > /dev/null 2>&1 || fail "double wrote a checkpoint: it was simulated"
stop_daemon s
note "ok (remnant of N_lar $nlar through Slurm; 2 x $nlar refused by the run, max-particles 80; no file read)"
