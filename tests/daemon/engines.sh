# engines.sh -- the server's engines (dustdemd serve --engines, docs/gpu.md):
# a job whose scene asks for an engine the server does not offer is refused
# at submit with a message naming the field, and nothing is queued (a
# campaign with such runs too); a
# server that offers gpu-host runs such a job to the CPU engine's result;
# --engines naming an engine that cannot run here stops the server at start.
. "$(dirname "$0")/lib.sh"

cat >"$TMP/cuda.json" <<'J'
{ "engine": "cuda",
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 5, "filling_factor": 0.4 } } }
J
sed 's/"cuda"/"gpu-host"/' "$TMP/cuda.json" >"$TMP/host.json"
sed 's/"cuda"/"cpu"/' "$TMP/cuda.json" >"$TMP/cpu.json"

start_daemon s
client submit "$TMP/cuda.json" >"$TMP/sub.out" 2>"$TMP/sub.err"
rc=$?
[ $rc -eq 3 ] || fail "a cuda job on a cpu-only server: exit $rc, expected 3 (refused)"
grep -q "engine: the scene asks for the cuda engine" "$TMP/sub.err" || fail "unclear refusal: $(cat "$TMP/sub.err")"
client list --json >"$TMP/list.json" || fail "list failed"
[ "$(json "$TMP/list.json" 'len(r["jobs"])')" = 0 ] || fail "the refused job was queued"
# a campaign whose runs ask for it: refused whole, nothing created
cat >"$TMP/camp.json" <<'J'
{ "name": "gpucamp",
  "scene": { "engine": "cuda", "setup": { "kind": "collision", "aggregate": { "radius_over_r1": 5, "filling_factor": 0.4 } } },
  "vary": { "setup.relative_velocity": [20, 60], "runs": 1 } }
J
rc=0
client campaign submit "$TMP/camp.json" >"$TMP/camp.out" 2>"$TMP/camp.err" || rc=$?
[ $rc -eq 3 ] || fail "a cuda campaign on a cpu-only server: exit $rc, expected 3 (refused): $(cat "$TMP/camp.err")"
grep -q "engine: the scene asks for the cuda engine" "$TMP/camp.err" || fail "unclear refusal: $(cat "$TMP/camp.err")"
[ -z "$(ls "$TMP/s/jobs")" ] && [ -z "$(ls "$TMP/s/campaigns")" ] || fail "a refused campaign left files"
stop_daemon s

start_daemon g --engines cpu,gpu-host
id_h=$(client submit "$TMP/host.json" --name host | head -n 1) || fail "gpu-host submit failed"
id_c=$(client submit "$TMP/cpu.json" --name cpu | head -n 1) || fail "cpu submit failed"
wait_for "$id_h" "j['state'] == 'done'" 120
wait_for "$id_c" "j['state'] == 'done'" 120
client result "$id_h" --json >"$TMP/h.json" || fail "result of the gpu-host job"
client result "$id_c" --json >"$TMP/c.json" || fail "result of the cpu job"
grep -q '"engine":[[:space:]]*"gpu-host"' "$TMP/h.json" || fail "the gpu-host job's result does not name its engine"
grep -v -e '"wall_seconds"' -e '"engine"' "$TMP/h.json" >"$TMP/h.cmp"
grep -v -e '"wall_seconds"' -e '"engine"' "$TMP/c.json" >"$TMP/c.cmp"
cmp -s "$TMP/h.cmp" "$TMP/c.cmp" || fail "gpu-host and cpu jobs differ"
stop_daemon g

if "$DUSTDEMD" serve --state "$TMP/x" --bind "ipc://$TMP/x.sock" --engines cpu,cuda >"$TMP/x.log" 2>&1; then
    note "a CUDA device is visible: the start-up refusal does not apply here"
else
    rc=$?
    [ $rc -eq 2 ] || fail "--engines cuda without a GPU: exit $rc, expected 2"
    grep -q "engines: the cuda engine cannot run here" "$TMP/x.log" || fail "unclear: $(cat "$TMP/x.log")"
fi
"$DUSTDEMD" serve --state "$TMP/y" --bind "ipc://$TMP/y.sock" --engines cpu,vulkan >"$TMP/y.log" 2>&1 &&
    fail "--engines vulkan accepted"
grep -q "unknown engine 'vulkan'" "$TMP/y.log" || fail "unclear: $(cat "$TMP/y.log")"
note ok
