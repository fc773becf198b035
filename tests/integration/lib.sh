# lib.sh -- helpers for the dustdemd integration scripts (sourced, POSIX sh).
#
# Every script is called as `sh SCRIPT DUSTDEMD SOURCE_DIR`.  After sourcing:
#   $DUSTDEMD  the program under test     $SRC  the source tree
#   $TMP       a fresh directory, removed on exit
#   fail MSG   report and exit 1           note MSG   progress to stderr
#   check_result FILE KIND   every required key of result.json is present
#                            (KIND: pair | collision), parsed with python3
#                            when available, else by grep
#   json_get FILE EXPR       python3 expression on the parsed object `r`
#   refuse NAME EXPECT       `dustdemd run $TMP/NAME.json` must exit 2 with EXPECT on stderr and
#                            write nothing (not even its --out directory)
# and from tests/holdlib.sh: await, await_hold, held, release, hold_file,
# hold_step, $HOLD_DEADLINE (runs held at named points, waits on conditions).
set -u
DUSTDEMD=${1:?usage: sh SCRIPT DUSTDEMD SOURCE_DIR}
SRC=${2:?usage: sh SCRIPT DUSTDEMD SOURCE_DIR}
TMP=$(mktemp -d) || exit 1
trap 'rm -rf "$TMP"' EXIT
SCRIPT_NAME=$(basename "$0" .sh)
unset DUSTDEM_HOLD # only where a test sets it
. "$(dirname "$0")/../holdlib.sh"

fail() {
    echo "FAIL $SCRIPT_NAME: $*" >&2
    for f in "$TMP"/*.stderr; do
        [ -f "$f" ] && { echo "--- $f" >&2; cat "$f" >&2; }
    done
    exit 1
}

note() {
    echo "$SCRIPT_NAME: $*" >&2
}

have_python() {
    command -v python3 >/dev/null 2>&1
}

RESULT_KEYS="version units n_total n_target n_projectile n_largest f_gro outcome fragments n_fragments
n_monomers largest steps time dt t_c wall_seconds stopped_because engine coordination_initial materials energy counters
effects scene"
PAIR_KEYS="relative_velocity_after restitution stuck"
COLLISION_KEYS="aggregates"

check_result() {
    file=$1
    kind=$2
    [ -f "$file" ] || fail "$file missing"
    if [ "$kind" = pair ]; then extra=$PAIR_KEYS; else extra=$COLLISION_KEYS; fi
    if have_python; then
        python3 - "$file" "$kind" $RESULT_KEYS $extra <<'PY' || fail "$file: key check failed"
import json, sys
path, kind, keys = sys.argv[1], sys.argv[2], sys.argv[3:]
with open(path) as f:
    r = json.load(f)
missing = [k for k in keys if k not in r]
energy = ["kinetic_translational", "kinetic_rotational", "u_normal", "u_sliding", "u_rolling", "u_twisting",
          "formed", "broken", "inelastic_sliding", "inelastic_rolling", "inelastic_twisting", "damping", "total"]
for part in ("initial", "final"):
    missing += ["energy.%s.%s" % (part, k) for k in energy if k not in r.get("energy", {}).get(part, {})]
if "drift" not in r.get("energy", {}):
    missing.append("energy.drift")
counters = ["contacts", "created", "deleted", "inelastic_sliding", "inelastic_rolling", "inelastic_twisting",
            "neighbour_builds"]
missing += ["counters." + k for k in counters if k not in r.get("counters", {})]
if kind == "collision":
    aggs = r.get("aggregates", [])
    if len(aggs) != 2:
        missing.append("aggregates[2]")
    for a in aggs:
        missing += ["aggregates." + k for k in ("role", "method", "material", "n", "contacts", "coordination",
                                                 "radius_of_gyration", "characteristic_radius", "filling_factor",
                                                 "histogram", "components") if k not in a]
        if a.get("method") == "cpe":
            missing += ["aggregates." + k for k in ("sites", "coordination_interior", "removal_skips") if k not in a]
if not isinstance(r.get("steps"), int):
    missing.append("steps (as an integer)")
if r.get("scene", {}).get("setup", {}).get("kind") != kind:
    missing.append("scene.setup.kind == " + kind)
if missing:
    print("missing: " + ", ".join(missing), file=sys.stderr)
    sys.exit(1)
PY
    else
        for k in $RESULT_KEYS $extra; do
            grep -q "\"$k\":" "$file" || fail "$file: key $k missing"
        done
    fi
}

json_get() {
    python3 -c 'import json, sys
r = json.load(open(sys.argv[1]))
print(eval(sys.argv[2]))' "$1" "$2"
}

refuse() {
    name=$1
    expect=$2
    out="$TMP/out_$name"
    rc=0
    "$DUSTDEMD" run "$TMP/$name.json" --out "$out" > "$TMP/$name.out" 2> "$TMP/$name.stderr" || rc=$?
    [ "$rc" -eq 2 ] || fail "$name: exit $rc, expected 2"
    grep -q -F -- "$expect" "$TMP/$name.stderr" || fail "$name: stderr does not say '$expect': $(cat "$TMP/$name.stderr")"
    [ ! -e "$out" ] || fail "$name: $out was created"
    rm -f "$TMP/$name.stderr"
}
