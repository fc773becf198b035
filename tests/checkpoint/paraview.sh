# paraview.sh -- the snapshot series opens in ParaView as a time series
# (pvpython: the XDMF reader sees every time step and the particle count).
# Skipped (exit 77) when pvpython is not installed.
. "$(dirname "$0")/lib.sh"

command -v pvpython > /dev/null 2>&1 || { note "pvpython not installed: skipped"; exit 77; }
write_scene "$TMP/s.json"
expect_rc 0 "snapshots" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/a" --snapshot-every-steps 500 --quiet
cat > "$TMP/open.py" <<'PY'
import sys
from paraview.simple import OpenDataFile, UpdatePipeline
r = OpenDataFile(sys.argv[1])
times = list(r.TimestepValues)
assert len(times) == 4, times
for t in times:
    UpdatePipeline(time=t, proxy=r)
    n = r.GetDataInformation().GetNumberOfPoints()
    assert n == 274, (t, n)
names = [r.PointData.keys()[i] for i in range(len(r.PointData.keys()))]
for want in ("velocity", "angular_velocity", "radius", "fragment", "id"):
    assert want in names, names
print("ok", len(times), "time steps")
PY
pvpython "$TMP/open.py" "$TMP/a/snapshots.xmf" > "$TMP/pv.out" 2> "$TMP/pv.stderr" ||
    fail "pvpython: $(tail -5 "$TMP/pv.stderr")"
grep -q "^ok 4 time steps" "$TMP/pv.out" || fail "pvpython: $(cat "$TMP/pv.out")"
note ok
