# watch.sh -- the pictures of a run (docs/diagnostics.md, "Pictures"):
#   - `dustdemd plot DIR --out OUT` of a short real collision writes
#     energy.png, compression.png and coordination.png (PNGs that decode, of
#     the terminal's size, not blank) and its data, whose columns are the
#     diagnostics.csv rows rescaled (t/T_R with T_R from result.json); a
#     torn last line (a run writing it) is left out;
#   - `dustdemd render DIR --out OUT` draws one PNG per state (each snapshot,
#     the first and the last checkpoint) and a grid; in the render of step
#     0, two aggregates apart along x (target at -x, projectile at +x by
#     construction of the set-up), the target's colour lies left of the
#     projectile's and both fill an area (the legend's sample circles aside);
#   - --at picks the state nearest to each time;
#   - bad options and folders without what is needed are refused (exit 2)
#     naming the option or the file.
. "$(dirname "$0")/lib.sh"
command -v gnuplot >/dev/null 2>&1 || { note "gnuplot missing: skipped"; exit 0; }
PNGPY="$(dirname "$0")/png.py"

cat > "$TMP/s.json" <<J
{ "effects": { "damping": { "model": "viscous", "ratio": 0.05 } },
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 7, "filling_factor": 0.4 } },
  "time_step": 0.05, "snapshots": { "every_steps": 500 },
  "stop": { "max_time": 2e-8, "when_decided": false } }
J
"$DUSTDEMD" run "$TMP/s.json" --out "$TMP/run" --quiet > "$TMP/run.stdout" 2> "$TMP/run.stderr" || fail "the run failed"

# ---- plot
"$DUSTDEMD" plot "$TMP/run" --out "$TMP/plot" > "$TMP/plot.stdout" 2> "$TMP/plot.stderr" || fail "plot failed"
python3 - "$PNGPY" "$TMP/plot" "$TMP/run" <<'P' || fail "plot: see above"
import csv, importlib.util, json, os, sys
spec = importlib.util.spec_from_file_location("png", sys.argv[1]); png = importlib.util.module_from_spec(spec)
spec.loader.exec_module(png)
out, run = sys.argv[2], sys.argv[3]
for name in ("energy.png", "compression.png", "coordination.png"):
    w, h, rows = png.read(os.path.join(out, name))
    assert (w, h) == (1000, 620), (name, w, h)
    colours = {p for r in rows[::7] for p in r[::7]}
    assert len(colours) > 8, (name, "nearly blank", len(colours))
res = json.load(open(os.path.join(run, "result.json")))
t_r = res["scene"]["setup"]["crossing_radius"] / res["scene"]["setup"]["relative_velocity"]
diag = list(csv.DictReader(open(os.path.join(run, "diagnostics.csv"))))
dat = [l.split() for l in open(os.path.join(out, "diagnostics.dat")) if not l.startswith("#")]
assert len(dat) == len(diag), (len(dat), len(diag))
e0 = float(diag[0]["e_kin"])
for d, r in zip(dat, diag):
    assert abs(float(d[0]) - float(r["t"]) / t_r) <= 1e-8 * max(1, float(d[0])), (d[0], r["t"])
    assert abs(float(d[6]) - 1e6 * float(r["compression_length"])) <= 1e-8, (d[6], r["compression_length"])
    assert abs(float(d[8]) - float(r["e_kin"]) / e0) <= 1e-8, (d[8], r["e_kin"])
    dis = sum(float(r[k]) for k in ("e_normal", "e_sliding", "e_rolling", "e_twisting", "e_damping")) / e0
    assert abs(float(d[14]) - dis) <= 1e-8, (d[14], dis)
P
note "plot: three PNGs, the data equal to diagnostics.csv rescaled"
# a run still writing its last line: the complete rows are plotted
mkdir "$TMP/torn" && cp "$TMP/run/diagnostics.csv" "$TMP/run/result.json" "$TMP/torn/" && printf '1500,2.0e-8,6' >> "$TMP/torn/diagnostics.csv"
"$DUSTDEMD" plot "$TMP/torn" --out "$TMP/tornplot" > "$TMP/torn.stdout" 2> "$TMP/torn.stderr" || fail "plot of a torn last line failed"
cmp -s "$TMP/plot/diagnostics.dat" "$TMP/tornplot/diagnostics.dat" || fail "plot of a torn last line: other data"

# ---- render: every state, then the colours of step 0
"$DUSTDEMD" render "$TMP/run" --out "$TMP/ren" > "$TMP/ren.stdout" 2> "$TMP/ren.stderr" || fail "render failed"
for s in 000000000000 000000000500 000000001000 000000001462; do
    [ -s "$TMP/ren/render-$s.png" ] || fail "render wrote no render-$s.png: $(ls "$TMP/ren")"
done
[ -s "$TMP/ren/render-grid.png" ] || fail "render wrote no render-grid.png"
[ "$(ls "$TMP/ren" | grep -c '^render-[0-9]*\.png$')" -eq 4 ] || fail "render: not one PNG per state: $(ls "$TMP/ren")"
python3 - "$PNGPY" "$TMP/ren/render-000000000000.png" "$TMP/ren/render-grid.png" <<'P' || fail "render: see above"
import importlib.util, sys
spec = importlib.util.spec_from_file_location("png", sys.argv[1]); png = importlib.util.module_from_spec(spec)
spec.loader.exec_module(png)
w, h, rows = png.read(sys.argv[2])
TARGET, PROJECTILE = (0x20, 0x60, 0xc0), (0xe0, 0x70, 0x10)  # watch_cmd.c COLOUR_TARGET, COLOUR_PROJECTILE
t = sorted(x for r in rows for x, p in enumerate(r) if p == TARGET)
q = sorted(x for r in rows for x, p in enumerate(r) if p == PROJECTILE)
assert len(t) > 5000 and len(q) > 5000, ("too few pixels of a colour", len(t), len(q))
# the legend's two sample circles (a few dozen pixels) aside: the 0.5 % tails
t_hi, q_lo = t[int(0.995 * len(t))], q[int(0.005 * len(q))]
assert t_hi < q_lo, ("target pixels right of projectile pixels", t_hi, q_lo)
assert sum(t) / len(t) < w / 2 < sum(q) / len(q), (sum(t) / len(t), sum(q) / len(q), w)
gw, gh, grows = png.read(sys.argv[3])
assert gw > w and sum(p == TARGET for r in grows for p in r) > 1000, (gw, gh)
P
note "render: one PNG per state and a grid; at step 0 the target's colour left of the projectile's"

# ---- --at: the nearest states, each once
"$DUSTDEMD" render "$TMP/run" --out "$TMP/at" --at 0.0065,0.0068,1 > "$TMP/at.stdout" 2> "$TMP/at.stderr" || fail "render --at failed"
[ "$(ls "$TMP/at" | grep '^render-[0-9]*\.png$' | tr '\n' ' ')" = "render-000000000500.png render-000000001462.png " ] ||
    fail "render --at 0.0065,0.0068,1 (us): $(ls "$TMP/at" | tr '\n' ' ')"
note "render --at: the nearest state to each time"

# ---- refusals
expect_refusal() { # WHAT EXPECT CMD...
    _what=$1 _want=$2
    shift 2
    _rc=0
    "$@" > "$TMP/ref.stdout" 2> "$TMP/ref.stderr" || _rc=$?
    [ "$_rc" -eq 2 ] || fail "$_what: exit $_rc, expected 2"
    grep -qF -- "$_want" "$TMP/ref.stderr" || fail "$_what: stderr lacks '$_want': $(cat "$TMP/ref.stderr")"
}
expect_refusal "--at not a number" "--at: 'abc' is not a time in us" "$DUSTDEMD" render "$TMP/run" --out "$TMP/x1" --at 0.1,abc
expect_refusal "--at negative" "--at: '-1' is not a time in us" "$DUSTDEMD" render "$TMP/run" --out "$TMP/x1" --at -1
expect_refusal "--at without value" "--at needs a value" "$DUSTDEMD" render "$TMP/run" --out "$TMP/x1" --at
expect_refusal "render without --out" "--out OUT is required" "$DUSTDEMD" render "$TMP/run"
expect_refusal "plot without --out" "--out OUT is required" "$DUSTDEMD" plot "$TMP/run"
expect_refusal "unknown option" "unexpected argument '--bogus'" "$DUSTDEMD" plot "$TMP/run" --out "$TMP/x1" --bogus
expect_refusal "plot --at" "unexpected argument '--at'" "$DUSTDEMD" plot "$TMP/run" --out "$TMP/x1" --at 1
mkdir -p "$TMP/empty"
expect_refusal "plot of a folder without diagnostics" "diagnostics.csv" "$DUSTDEMD" plot "$TMP/empty" --out "$TMP/x1"
expect_refusal "render of a folder without checkpoints" "has no checkpoint" "$DUSTDEMD" render "$TMP/empty" --out "$TMP/x1"
[ ! -e "$TMP/x1" ] || fail "a refused command created its --out folder"
note "bad options and folders refused, naming the option or the file"
