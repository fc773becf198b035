# engines.sh -- the engine choice of a run (docs/gpu.md): a scene run on the
# device engine's host backend ("gpu-host") gives the CPU engine's
# result.json but for the engine and wall-time lines; a checkpoint written
# by one engine resumes on the other to the same result; asking for an
# engine this machine cannot run is refused before anything is written.
. "$(dirname "$0")/lib.sh"

cat > "$TMP/scene.json" <<'J'
{ "engine": "gpu-host",
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 6, "filling_factor": 0.4 } },
  "stop": { "max_time": 1.5e-7 } }
J
strip() { grep -v -e '"wall_seconds"' -e '"engine"' "$1"; }

"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/gpu" --quiet > /dev/null 2> "$TMP/gpu.stderr" || fail "gpu-host run: exit $?"
check_result "$TMP/gpu/result.json" collision
grep -q '"engine":[[:space:]]*"gpu-host"' "$TMP/gpu/result.json" || fail "result.json does not name the gpu-host engine"
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/cpu" --engine cpu --quiet > /dev/null 2> "$TMP/cpu.stderr" ||
    fail "--engine cpu run: exit $?"
strip "$TMP/gpu/result.json" > "$TMP/a.json"
strip "$TMP/cpu/result.json" > "$TMP/b.json"
cmp "$TMP/a.json" "$TMP/b.json" >&2 || fail "gpu-host and cpu results differ"

# gpu-host until step 1200, checkpoint, then the CPU engine to the end; and the reverse
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/x" --stop-at-step 1200 --quiet > /dev/null 2> "$TMP/x1.stderr"
[ $? -eq 4 ] || fail "--stop-at-step did not stop with exit 4"
"$DUSTDEMD" run --resume "$TMP/x" --engine cpu --quiet > /dev/null 2> "$TMP/x2.stderr" || fail "resume on cpu: exit $?"
strip "$TMP/x/result.json" > "$TMP/c.json"
cmp "$TMP/a.json" "$TMP/c.json" >&2 || fail "gpu-host checkpoint resumed on cpu differs"
grep -q '"engine":[[:space:]]*"cpu"' "$TMP/x/result.json" || fail "the resumed result does not name the cpu engine"
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/y" --engine cpu --stop-at-step 900 --quiet > /dev/null 2> "$TMP/y1.stderr"
[ $? -eq 4 ] || fail "--stop-at-step (cpu) did not stop with exit 4"
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/y" --resume-or-start --quiet > /dev/null 2> "$TMP/y2.stderr" ||
    fail "resume-or-start on the scene's engine: exit $?"
strip "$TMP/y/result.json" > "$TMP/d.json"
cmp "$TMP/a.json" "$TMP/d.json" >&2 || fail "cpu checkpoint resumed on gpu-host differs"

# an engine that cannot run here is refused with the reason, nothing written
if "$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/z" --engine cuda --quiet > /dev/null 2> "$TMP/z.stderr"; then
    note "a CUDA device is visible: the refusal case does not apply here"
else
    rc=$?
    [ "$rc" -eq 2 ] || fail "--engine cuda without a GPU: exit $rc, expected 2"
    grep -q -i 'cuda' "$TMP/z.stderr" || fail "the refusal does not say why: $(cat "$TMP/z.stderr")"
    [ ! -e "$TMP/z/result.json" ] || fail "a refused run wrote a result"
    ls "$TMP/z"/checkpoint-* > /dev/null 2>&1 && fail "a refused run wrote a checkpoint"
fi
"$DUSTDEMD" run "$TMP/scene.json" --out "$TMP/w" --engine opencl > /dev/null 2> "$TMP/w.stderr" && fail "--engine opencl accepted"
grep -q 'cpu, cuda or gpu-host' "$TMP/w.stderr" || fail "bad --engine value not explained"
note ok
