# bad_scene.sh -- a bad scene is refused before any work: exit 2, a message
# on stderr naming the field, and nothing written (not even DIR).
. "$(dirname "$0")/lib.sh"

cat > "$TMP/range.json" <<'J'
{ "setup": { "kind": "collision", "relative_velocity": 5,
             "aggregate": { "radius_over_r1": 10, "filling_factor": 1.2 } } }
J
refuse range "scene.setup.aggregate.filling_factor must be in (0, 0.74], got 1.2"

cat > "$TMP/unknown.json" <<'J'
{ "setup": { "kind": "pair", "relative_velocity": 8 }, "effects": { "rolling": "foo" } }
J
refuse unknown "scene.effects.rolling: unknown effect 'foo'"

cat > "$TMP/dup.json" <<'J'
{ "setup": { "kind": "pair", "relative_velocity": 8, "relative_velocity": 3 } }
J
refuse dup "scene.setup: duplicate key 'relative_velocity'"

cat > "$TMP/missing.json" <<'J'
{ "setup": { "relative_velocity": 8 } }
J
refuse missing "scene.setup.kind is required"

cat > "$TMP/damping.json" <<'J'
{ "setup": { "kind": "pair", "relative_velocity": 8 }, "effects": { "damping": "viscous" } }
J
refuse damping "scene.effects.damping.ratio is required"

printf '{ "setup": { "kind": "pair", ' > "$TMP/truncated.json"
refuse truncated "not valid JSON"

# Passes the format but not the physics: a time step beyond the stability limit.
cat > "$TMP/unstable.json" <<'J'
{ "setup": { "kind": "pair", "relative_velocity": 8 }, "time_step": 0.9 }
J
refuse unstable "time_step"
note ok
