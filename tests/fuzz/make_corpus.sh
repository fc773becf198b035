# make_corpus.sh -- (re)makes the seed files of tests/fuzz/corpus-hdf5: a
# real checkpoint and snapshot of a 22-particle collision, and checkpoints
# and snapshots crafted as in tests/checkpoint/crafted.sh.  The checkpoints
# carry this build's model id, so remake them when it changes (a reader of
# another model refuses them early, and the fuzzer would not get past that).
#   sh tests/fuzz/make_corpus.sh BUILD_DIR     (e.g. build)
set -eu
cd "$(dirname "$0")/../.."
B=${1:?usage: sh tests/fuzz/make_corpus.sh BUILD_DIR}
D=$B/daemon/dustdemd
T=$B/tests/checkpoint/ckpt_tool
C=tests/fuzz/corpus-hdf5
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
cat > "$W/s.json" <<J
{ "effects": { "damping": { "model": "viscous", "ratio": 0.05 } },
  "setup": { "kind": "collision", "relative_velocity": 20, "seed": 3,
             "aggregate": { "radius_over_r1": 3, "filling_factor": 0.4 } },
  "time_step": 0.05, "stop": { "max_time": 2e-9, "when_decided": false } }
J
"$D" run "$W/s.json" --out "$W/r" --checkpoint-every-steps 50 --snapshot-every-steps 100 --stop-at-step 100 \
    --quiet || [ $? -eq 4 ]
mkdir -p "$C"
ck=$W/r/checkpoint-000000000100.h5
sn=$W/r/snapshots/snapshot-000000000100.h5
cp "$ck" "$C/checkpoint-22.h5"
cp "$sn" "$C/snapshot-22.h5"
contacts() { # FILE M
    "$T" set-column "$1" /dustdem/restart/integers n_contacts "$2"
    for e in /connectivity/contacts:2 /dustdem/restart/contacts/sqrt_q: /dustdem/restart/contacts/pointer_i:3 \
        /dustdem/restart/contacts/pointer_j:3 /dustdem/restart/contacts/twist_angle: \
        /dustdem/restart/contacts/normal_prev:3 /dustdem/restart/contacts/damping_force:; do
        "$T" empty-dataset "$1" "${e%%:*}" "$2" ${e#*:}
    done
}
cp "$ck" "$C/crafted-contacts-2p61.h5" && contacts "$C/crafted-contacts-2p61.h5" '2^61'
cp "$ck" "$C/crafted-contacts-2p22.h5" && contacts "$C/crafted-contacts-2p22.h5" '2^22'
cp "$ck" "$C/crafted-position-huge.h5"
"$T" set-column "$C/crafted-position-huge.h5" /dustdem/restart/integers n 2147483647
"$T" empty-dataset "$C/crafted-position-huge.h5" /particles/all/position 2147483647 3
cp "$ck" "$C/crafted-x_ref-nodata.h5" && "$T" empty-dataset "$C/crafted-x_ref-nodata.h5" /dustdem/restart/x_ref 22 3
cp "$ck" "$C/crafted-scene-nodata.h5" && "$T" empty-dataset "$C/crafted-scene-nodata.h5" /dustdem/restart/scene_json 1
cp "$sn" "$C/crafted-snapshot-huge.h5"
"$T" empty-dataset "$C/crafted-snapshot-huge.h5" /particles/all/position 2147483647 3
cp "$sn" "$C/crafted-snapshot-radius-nodata.h5"
"$T" empty-dataset "$C/crafted-snapshot-radius-nodata.h5" /particles/all/radius 22
ls -l "$C"
