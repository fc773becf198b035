# remnant.sh -- "the largest remnant of job X" through a real daemon: a
# finished job keeps its final state (by default as a snapshot:
# --keep-finished), a second job names it with
# "method": "file", "job": X and collides that remnant (exactly X's N_lar
# particles) with a BPCA aggregate; a scene that names a file path is
# refused at submit (the server reads no file a scene names; more in
# paths.sh), and a scene naming an unknown job fails with the reason
# (nothing else changes).
. "$(dirname "$0")/lib.sh"

tiny_scene "$TMP/first.json" 4
start_daemon s
client submit "$TMP/first.json" --id first >/dev/null 2>"$TMP/submit.err" || fail "submit failed"
client watch first --interval 0.2 2>/dev/null || fail "watch first: exit $?"
client result first --json >"$TMP/first_result.json" || fail "result first failed"
nlar=$(json "$TMP/first_result.json" 'r["n_largest"]')
ls "$TMP/s/jobs/first/"snapshots/snapshot-*.h5 >/dev/null 2>&1 || fail "the finished job kept no final snapshot"
! ls "$TMP/s/jobs/first/"checkpoint-*.h5 >/dev/null 2>&1 || fail "the finished job kept a checkpoint (keep-finished snapshot)"

cat > "$TMP/again.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "job": "first", "select": "largest" },
             "projectile": { "method": "bpca", "n_particles": 20 } },
  "stop": { "max_time": 3e-9 } }
J
client submit "$TMP/again.json" --id again >/dev/null 2>"$TMP/submit2.err" || fail "submit again: $(cat "$TMP/submit2.err")"
client watch again --interval 0.2 2>/dev/null || fail "watch again: exit $?"
client result again --json >"$TMP/again_result.json" || fail "result again failed"
[ "$(json "$TMP/again_result.json" 'r["aggregates"][0]["n"]')" = "$nlar" ] ||
    fail "the remnant has $(json "$TMP/again_result.json" 'r["aggregates"][0]["n"]') particles, N_lar of job first was $nlar"
[ "$(json "$TMP/again_result.json" 'r["aggregates"][0]["job"] + " " + r["aggregates"][1]["method"]')" = "first bpca" ] ||
    fail "the result does not record the sources"

cat > "$TMP/path.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "path": "$TMP/s/jobs/first" } } }
J
client submit "$TMP/path.json" --id bypath >/dev/null 2>"$TMP/bypath.err" && fail "a scene naming a file was accepted"
grep -q "scene.setup.aggregate.path: the job server reads no file a scene names" "$TMP/bypath.err" ||
    fail "bypath: $(cat "$TMP/bypath.err")"
[ ! -e "$TMP/s/jobs/bypath" ] || fail "a refused scene left a job folder"

sed 's/"job": "first"/"job": "nosuchjob"/' "$TMP/again.json" > "$TMP/unknown.json"
client submit "$TMP/unknown.json" --id unknown >/dev/null 2>&1 || fail "submit unknown failed"
client watch unknown --interval 0.2 2>/dev/null && fail "a scene naming an unknown job ran"
client status unknown --json >"$TMP/unknown.json.out" || fail "status unknown failed"
json "$TMP/unknown.json.out" 'r["jobs"][0]["state"] + " " + r["jobs"][0].get("message", "")' |
    grep -q "^failed .*there is no job 'nosuchjob' on this server" || fail "unknown: $(cat "$TMP/unknown.json.out")"
stop_daemon s
note "ok (remnant of N_lar = $nlar collided again)"
