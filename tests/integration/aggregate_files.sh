# aggregate_files.sh -- aggregates made as the literature makes them and read
# from files, through dustdemd run as a black box:
#   - a BPCA pair and a CPE pair at a coordination target run (shortened
#     copies of examples/collision_bpca.json and
#     examples/collision_cpe_coordination.json), and result.json records the
#     method, the measured structure and the material of both aggregates;
#   - a CSV aggregate (path relative to the scene file) is collided with a
#     silicate projectile: both materials in the result;
#   - the largest remnant of a finished run (its directory) is collided again:
#     the target has exactly the first run's N_lar particles;
#   - bad files are refused before any work -- exit 2, a message naming the
#     line or the dataset, and nothing written (not even DIR): non-finite
#     numbers, overlapping grains, a disconnected set, a million-line file of
#     garbage, a broken HDF5 file, "job" outside the job server, and a
#     coordination number out of reach.
. "$(dirname "$0")/lib.sh"

run_ok() {
    name=$1
    shift
    "$DUSTDEMD" run "$TMP/$name.json" --out "$TMP/out_$name" --quiet "$@" > "$TMP/$name.out" 2> "$TMP/$name.stderr" ||
        fail "$name: exit $?"
    rm -f "$TMP/$name.stderr"
}


have_python || { note "python3 missing: skipped"; exit 0; }

# The two examples, shortened (the full ones run in seconds to a minute).
python3 - "$SRC/examples/collision_bpca.json" "$TMP/bpca.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); s["stop"] = {"max_time": 5e-8}
json.dump(s, open(sys.argv[2], "w"))
PY
run_ok bpca
check_result "$TMP/out_bpca/result.json" collision
[ "$(json_get "$TMP/out_bpca/result.json" 'r["aggregates"][0]["method"] + " " + str(r["aggregates"][1]["n"])')" = "bpca 256" ] ||
    fail "bpca: method or N not recorded"
json_get "$TMP/out_bpca/result.json" '1 if 0.08 < r["aggregates"][0]["filling_factor"] < 0.2 and r["aggregates"][0]["coordination"] < 2.2 else 0' |
    grep -q 1 || fail "bpca: structure out of range"

python3 - "$SRC/examples/collision_cpe_coordination.json" "$TMP/cpe.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); s["stop"] = {"max_time": 5e-8}
json.dump(s, open(sys.argv[2], "w"))
PY
run_ok cpe
json_get "$TMP/out_cpe/result.json" \
    'all(abs(a["coordination"] - a["coordination_target"]) <= 0.1 and a["n"] == 400 for a in r["aggregates"])' |
    grep -q True || fail "cpe: coordination target not met or not recorded"

# A CSV aggregate beside its scene, and a silicate BPCA projectile.
mkdir -p "$TMP/scenes"
python3 - "$TMP/scenes/chain.csv" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    f.write("# an L of 12 touching ice grains\nx,y,z\n")
    for i in range(6):
        f.write("%.17g, 0, 0\n" % (2e-7 * i))
    for i in range(1, 7):
        f.write("%.17g, %.17g, 0\n" % (1e-6, 2e-7 * i))
PY
cat > "$TMP/scenes/csv.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 3,
             "aggregate": { "method": "file", "path": "chain.csv" },
             "projectile": { "method": "bpca", "n_particles": 32, "material": "silicate" } },
  "stop": { "max_time": 2e-8 } }
J
"$DUSTDEMD" run "$TMP/scenes/csv.json" --out "$TMP/out_csv" --quiet > "$TMP/csv.out" 2> "$TMP/csv.stderr" ||
    fail "csv: exit $?"
rm -f "$TMP/csv.stderr"
check_result "$TMP/out_csv/result.json" collision
[ "$(json_get "$TMP/out_csv/result.json" \
    'str(r["aggregates"][0]["n"]) + " " + r["aggregates"][0]["material"]["name"] + " " + r["aggregates"][1]["material"]["name"] + " " + r["aggregates"][0]["path"]')" = "12 ice silicate chain.csv" ] ||
    fail "csv: aggregates not recorded as read"
[ "$(json_get "$TMP/out_csv/result.json" '" ".join(m["name"] for m in r["materials"])')" = "ice silicate" ] ||
    fail "csv: the result's material table is not ice, silicate"

# The largest remnant of a finished run, collided again.
cat > "$TMP/first.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 40, "seed": 3,
             "aggregate": { "radius_over_r1": 4, "filling_factor": 0.4 } } }
J
run_ok first
nlar=$(json_get "$TMP/out_first/result.json" 'r["n_largest"]')
cat > "$TMP/again.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "path": "$TMP/out_first", "select": "largest" },
             "projectile": { "method": "bcca", "n_particles": 16 } },
  "stop": { "max_time": 2e-8 } }
J
run_ok again
[ "$(json_get "$TMP/out_again/result.json" 'r["aggregates"][0]["n"]')" = "$nlar" ] ||
    fail "again: the remnant has $(json_get "$TMP/out_again/result.json" 'r["aggregates"][0]["n"]') particles, N_lar was $nlar"
note "remnant of N_lar = $nlar collided again"

# Bad files: refused before any work.
bad_scene() {
    cat > "$TMP/$1.json" <<J
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "method": "file", "path": "$TMP/$1.csv" } } }
J
}
printf 'x,y,z\n0,0,0\n2e-7,0,nan\n' > "$TMP/nonfinite.csv"
bad_scene nonfinite
refuse nonfinite "nonfinite.csv line 3: field 3 (z) is not finite; expected a finite number"

printf '0,0,0\n2e-7,0,0\n2.1e-7,0,0\n' > "$TMP/overlap.csv"
bad_scene overlap
refuse overlap "overlap.csv line 2 and line 3: grains overlap by"

printf '0,0,0\n2e-7,0,0\n1e-5,0,0\n' > "$TMP/apart.csv"
bad_scene apart
refuse apart "apart.csv: the particles form 2 separate clusters"

awk 'BEGIN { for (i = 0; i < 1000000; i++) print "lorem ipsum ]{ garbage " i }' > "$TMP/garbage.csv"
bad_scene garbage
refuse garbage "garbage.csv line 1: 1 field"

# the HDF5 signature and nothing else: told from its content (not its name), and refused as HDF5
printf '\211HDF\r\n\032\n' > "$TMP/fake.csv"
bad_scene fake
refuse fake "does not open as HDF5"

cat > "$TMP/job.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 5, "aggregate": { "method": "file", "job": "abc" } } }
J
refuse job "scene.setup.aggregate.job: only the job server (dustdemd serve) resolves job ids"

cat > "$TMP/reach.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "radius_over_r1": 10, "filling_factor": 0.4, "coordination_number": 11.5 } } }
J
refuse reach "is out of reach for radius_over_r1 10 and filling_factor 0.4: the tuned extraction reaches C in ["
note "ok"
