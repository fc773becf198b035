# diagnostics.sh -- DIR/diagnostics.csv (docs/diagnostics.md,
# daemon/state/diagnostics.h):
#   - on by default for collisions: a header, a row every
#     max(ceil(max_steps / 400), 50) steps from step 0, and the last step's row,
#     whose energies are result.json's energy.final exactly;
#   - "diagnostics": {"every_steps": 0} writes no file and changes no result;
#   - continuity: a run stopped by SIGTERM while held (checkpoint at the hold
#     step), or killed by SIGKILL with rows written after its last
#     checkpoint (and a torn last line), then resumed, ends with a file byte
#     for byte that of a run never stopped; a resume without the scene file
#     keeps the cadence (the option is stored in the checkpoint);
#   - bad options are refused naming the field, nothing written.
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json" # 1462 steps
# with_diag FILE JSON: s.json with the run option "diagnostics": JSON
with_diag() {
    sed "s/\"time_step\": 0.05,/\"time_step\": 0.05, \"diagnostics\": $2,/" "$TMP/s.json" > "$1"
}
run_ref "$TMP/ref" "$TMP/s.json"
csv="$TMP/ref/diagnostics.csv"
[ -f "$csv" ] || fail "a collision wrote no diagnostics.csv by default"
python3 - "$csv" "$TMP/ref/result.json" <<'P' || fail "diagnostics.csv of the reference run: see above"
import csv, json, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
res = json.load(open(sys.argv[2]))
head = open(sys.argv[1]).readline().strip().split(",")
want = ["step", "t", "contacts", "contacts_between", "coordination", "compression_length", "separation", "e_kin", "e_normal",
        "e_sliding", "e_rolling", "e_twisting", "e_damping", "e_total"]
assert head == want, head
steps = [int(r["step"]) for r in rows]
every = max(math.ceil(res["steps"] / 400), 50)
assert steps[0] == 0 and steps[-1] == res["steps"], (steps[:3], steps[-3:], res["steps"])
assert steps[:-1] == list(range(0, res["steps"], every)) or steps == list(range(0, res["steps"] + 1, every)), steps
assert len(rows) == len(range(0, res["steps"], every)) + 1, len(rows)
last = {k: float(v) for k, v in rows[-1].items()}
e = res["energy"]["final"]
checks = [("e_kin", e["kinetic_translational"] + e["kinetic_rotational"]),
          ("e_normal", e["formed"] + e["broken"]), ("e_sliding", e["inelastic_sliding"]),
          ("e_rolling", e["inelastic_rolling"]), ("e_twisting", e["inelastic_twisting"]),
          ("e_damping", e["damping"]), ("e_total", e["total"]), ("t", res["time"])]
for k, v in checks:
    assert last[k] == v, (k, last[k], v)
assert last["e_normal"] > 0 and last["e_damping"] > 0, last
# apart at step 0, touching later
first = {k: float(v) for k, v in rows[0].items()}
assert first["compression_length"] == 0 and first["contacts_between"] == 0 and first["separation"] > 0, first
assert max(float(r["compression_length"]) for r in rows) > 0
assert all(float(r["coordination"]) == 2 * int(r["contacts"]) / res["n_total"] for r in rows[:1])
P
note "on by default: $(($(wc -l < "$csv") - 1)) rows, the last row's energies are result.json's"

# -- off: no file, the same result
with_diag "$TMP/off.json" '{ "every_steps": 0 }'
expect_rc 0 "diagnostics off" "$DUSTDEMD" run "$TMP/off.json" --out "$TMP/off" --quiet
[ ! -e "$TMP/off/diagnostics.csv" ] || fail "every_steps 0 wrote diagnostics.csv"
same_result "$TMP/ref" "$TMP/off"
note "every_steps 0: no file, the same result"

# bg DIR SCENE [ARGS]: dustdemd run in the background (pid in $pid)
bg() {
    _d=$1
    _s=$2
    shift 2
    "$DUSTDEMD" run "$_s" --out "$_d" --quiet "$@" > /dev/null 2> "$_d.stderr" &
    pid=$!
}
finish() {
    _rc=0
    wait "$pid" || _rc=$?
    [ "$_rc" -eq "$1" ] || fail "$2: exit $_rc, expected $1"
}

# -- SIGKILL with rows after the last checkpoint (700), plus a torn line
d="$TMP/kill"
DUSTDEM_HOLD=step:750 bg "$d" "$TMP/s.json" --checkpoint-every-steps 100
await_hold "$d" step:750 "$pid"
kill -KILL "$pid"
wait "$pid" 2> /dev/null || true
rm -f "$d/hold.step-750"
tail -1 "$d/diagnostics.csv" | grep -q '^750,' || fail "killed at 750: the last row is not step 750"
printf '75' >> "$d/diagnostics.csv"
expect_rc 0 "resumed after SIGKILL" "$DUSTDEMD" run --resume "$d" --quiet
grep -q "step 700" "$LAST_ERR" || fail "did not resume from step 700: $(cat "$LAST_ERR")"
same_result "$TMP/ref" "$d"
cmp "$csv" "$d/diagnostics.csv" || fail "SIGKILL and resume: diagnostics.csv differs from the uninterrupted run's"
note "SIGKILL after rows past the checkpoint, resumed: byte-equal"

# -- SIGTERM while held at a step off the cadence; the stored cadence
with_diag "$TMP/d50.json" '{ "every_steps": 50 }'
run_ref "$TMP/ref50" "$TMP/d50.json"
[ "$(sed -n 2p "$TMP/ref50/diagnostics.csv" | cut -d, -f1),$(sed -n 3p "$TMP/ref50/diagnostics.csv" | cut -d, -f1)" = 0,50 ] ||
    fail "every_steps 50: $(head -3 "$TMP/ref50/diagnostics.csv")"
d="$TMP/term"
DUSTDEM_HOLD=step:633 bg "$d" "$TMP/d50.json"
await_hold "$d" step:633 "$pid"
kill -TERM "$pid"
finish 4 "SIGTERM held at step 633"
[ -f "$d/checkpoint-000000000633.h5" ] || fail "no checkpoint of step 633"
tail -1 "$d/diagnostics.csv" | grep -q '^600,' || fail "stopped at 633: the last row is not step 600"
expect_rc 0 "resumed after SIGTERM" "$DUSTDEMD" run --resume "$d" --quiet
cmp "$TMP/ref50/diagnostics.csv" "$d/diagnostics.csv" || fail "SIGTERM and resume: diagnostics.csv differs"
same_result "$TMP/ref50" "$d"
note "SIGTERM at step 633, resumed from the checkpoint alone: byte-equal, cadence kept"

# -- bad options: refused naming the field, nothing written
for bad in '{ "every_steps": -1 }' '{ "every_steps": 2.5 }' '{ "every": 5 }' '5' '{ "every_steps": "10" }'; do
    with_diag "$TMP/bad.json" "$bad"
    expect_rc 2 "diagnostics $bad" "$DUSTDEMD" run "$TMP/bad.json" --out "$TMP/bad" --quiet
    grep -q "scene.diagnostics" "$LAST_ERR" || fail "diagnostics $bad: the message does not name the field: $(cat "$LAST_ERR")"
    [ ! -e "$TMP/bad" ] || fail "diagnostics $bad: $TMP/bad was written"
done
note "bad options refused naming scene.diagnostics"
note ok
