# snapshots.sh -- periodic snapshots (--snapshot-every-steps or the scene's
# snapshots.every_steps) are H5MD files that h5dump reads, and the XDMF
# sidecar lists them as a time series whose every DataItem names a dataset
# that exists with the stated shape (ckpt_tool xdmf-check; and the .xmf is
# well-formed XML); h5py, where installed, reads the H5MD skeleton.  A run stopped and resumed produces the same series:
# the same .xmf, byte for byte, and the same data in the snapshot files.
. "$(dirname "$0")/lib.sh"

write_scene "$TMP/s.json"
d="$TMP/a"
expect_rc 0 "snapshots" "$DUSTDEMD" run "$TMP/s.json" --out "$d" --snapshot-every-steps 250 --quiet
for s in 0 250 500 750 1000 1250 1462; do
    [ -f "$d/snapshots/snapshot-$(printf %012d $s).h5" ] || fail "no snapshot of step $s: $(ls "$d/snapshots")"
done
"$TOOL" xdmf-check "$d/snapshots.xmf" > "$TMP/x.out" 2> "$TMP/x.stderr" || fail "xdmf-check: $(cat "$TMP/x.stderr")"
grep -q "^7 grids, 42 data items, all present" "$TMP/x.out" || fail "xdmf-check: $(cat "$TMP/x.out")"
if have_python; then
    python3 - "$d/snapshots.xmf" <<'PY' || fail "the .xmf is not the expected XML"
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
coll = root.find("Domain/Grid")
assert coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal"
times = [float(g.find("Time").get("Value")) for g in coll.findall("Grid")]
assert len(times) == 7 and times == sorted(times) and times[0] == 0.0, times
for g in coll.findall("Grid"):
    assert g.find("Topology").get("TopologyType") == "Polyvertex"
    assert g.find("Geometry").get("GeometryType") == "XYZ"
    names = sorted(a.get("Name") for a in g.findall("Attribute"))
    assert names == ["angular_velocity", "fragment", "id", "radius", "velocity"], names
PY
fi
snap="$d/snapshots/snapshot-000000001462.h5"
h5dump -H "$snap" > "$TMP/h.out" 2>&1 || fail "h5dump cannot read $snap"
grep -A3 'DATASET "position"' "$TMP/h.out" | grep -q 'DATASPACE  SIMPLE { ( 274, 3 ) / ( 274, 3 ) }' ||
    fail "h5dump: position is not (274, 3)"
for ds in velocity angular_velocity radius id fragment; do
    grep -q "DATASET \"$ds\"" "$TMP/h.out" || fail "h5dump: no $ds in the snapshot"
done
h5dump -H "$(final_ckpt "$d")" > /dev/null 2>&1 || fail "h5dump cannot read the checkpoint"
grep -q 'GROUP "h5md"' "$TMP/h.out" || fail "h5dump: no /h5md in the snapshot"

# generic tools: h5py (when some python3 has it) reads the H5MD skeleton of
# a checkpoint and a snapshot, units and the contacts' particles_group
for py in python3 /usr/bin/python3; do
    command -v "$py" > /dev/null 2>&1 && "$py" -c 'import h5py' 2> /dev/null || continue
    "$py" - "$(final_ckpt "$d")" "$snap" <<'PY' > "$TMP/h5py.out" 2>&1 || fail "h5py: $(tail -3 "$TMP/h5py.out")"
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    assert list(f["h5md"].attrs["version"]) == [1, 1]
    assert f["h5md/creator"].attrs["name"] == b"dustdemd"
    assert [b for b in f["particles/all/box"].attrs["boundary"]] == [b"none"] * 3
    assert f["particles/all/position"].shape == (274, 3) and f["particles/all/position"].attrs["unit"] == b"m"
    c = f["connectivity/contacts"]
    assert c.shape[1] == 2 and f[c.attrs["particles_group"]].name == "/particles/all"
    assert (c[:, 0] < c[:, 1]).all()
with h5py.File(sys.argv[2], "r") as s:
    frag = s["particles/all/fragment"][:]
    assert frag.shape == (274,) and frag.min() == 0
print("h5py ok")
PY
    note "h5py ($py) reads the checkpoint and the snapshot"
    break
done

# stopped and resumed: the same series
expect_rc 4 "stop at 600" "$DUSTDEMD" run "$TMP/s.json" --out "$TMP/b" --snapshot-every-steps 250 --stop-at-step 600 \
    --quiet
expect_rc 0 "resume" "$DUSTDEMD" run --resume "$TMP/b" --quiet
cmp -s "$d/snapshots.xmf" "$TMP/b/snapshots.xmf" || fail "the resumed run's .xmf differs"
for s in 500 750 1462; do
    f=snapshots/snapshot-$(printf %012d $s).h5
    h5dump -m %.17g -d /particles/all/position -d /particles/all/velocity -d /particles/all/fragment "$d/$f" |
        sed 1d > "$TMP/sa.txt"
    h5dump -m %.17g -d /particles/all/position -d /particles/all/velocity -d /particles/all/fragment "$TMP/b/$f" |
        sed 1d > "$TMP/sb.txt"
    cmp -s "$TMP/sa.txt" "$TMP/sb.txt" || fail "snapshot of step $s differs after the resume"
done
same_result "$d" "$TMP/b"
note ok
