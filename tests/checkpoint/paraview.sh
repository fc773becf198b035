# paraview.sh -- the snapshot series opens in ParaView as a time series:
# its XDMF reader sees every time step, the particle count and the point
# fields.  Runs with pvpython, or pvbatch (Debian's paraview +
# python3-paraview ship pvbatch3.11); skipped (exit 77) when neither is
# installed.
. "$(dirname "$0")/lib.sh"

pv=
for c in pvpython pvbatch $(cd /usr/bin 2> /dev/null && ls pvbatch* 2> /dev/null); do
    if command -v "$c" > /dev/null 2>&1; then
        pv=$c
        break
    fi
done
[ -n "$pv" ] || { note "pvpython / pvbatch not installed: skipped"; exit 77; }
write_scene "$TMP/s.json"
expect_rc 0 "snapshots" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/a" --snapshot-every-steps 500 --quiet
cat > "$TMP/open.py" <<'PY'
import sys
from paraview.simple import OpenDataFile
r = OpenDataFile(sys.argv[1])
times = list(r.TimestepValues)
assert len(times) == 4, times
for t in times:
    # the proxy's own UpdatePipeline: paraview.simple's drops a time of 0.0
    r.UpdatePipeline(t)
    n = r.GetDataInformation().GetNumberOfPoints()
    assert n == 274, (t, n)
names = [r.PointData.keys()[i] for i in range(len(r.PointData.keys()))]
for want in ("velocity", "angular_velocity", "radius", "fragment", "id"):
    assert want in names, names
print("ok", len(times), "time steps")
PY
"$pv" "$TMP/open.py" "$TMP/a/snapshots.xmf" > "$TMP/pv.out" 2> "$TMP/pv.stderr" ||
    fail "$pv: $(tail -5 "$TMP/pv.stderr")"
grep -q "^ok 4 time steps" "$TMP/pv.out" || fail "$pv: $(cat "$TMP/pv.out")"
note "ok ($pv)"
