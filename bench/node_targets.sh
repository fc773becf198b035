#!/usr/bin/env bash
# bench/node_targets.sh -- the figures of docs/performance.md "Speed on one
# node" in one run, one after the other (about 6 minutes on 2 idle cores):
# dustdem against LAMMPS, 1 vs 2 threads, 1 vs 2 threads beside a CPU-bound
# process, normal-only against the full model, R_agg/r1 = 70 against 30 per
# thread (early, and R30 late in the collision), and the time to a decided
# R_agg/r1 = 30, 10 m/s collision on 2 threads.  Prints figures; asserts
# nothing.  Needs LAMMPS (`apt-get install lammps`) for the first part.
#
#   bash bench/node_targets.sh [--build DIR]
set -u
src=$(cd "$(dirname "$0")/.." && pwd)
build=$src/build
[ "${1:-}" = --build ] && build=$2
B=$build/bench/bench_throughput
[ -x "$B" ] || { echo "node_targets: $B not found: build first" >&2; exit 2; }
echo "== commit $(cd "$src" && git rev-parse --short HEAD 2> /dev/null || echo unknown); $(nproc) CPUs; $(uptime)"
echo "== serial, against LAMMPS"
bash "$src/bench/vs_lammps.sh" --reps 3 --steps 2000 --build "$build"
echo "== threads 1 vs 2 (R_agg/r1 = 30, 2000 steps, fixed threads)"
"$B" --steps 2000 --threads 1,2 --reps 3 --fixed-threads
echo "== shared machine (one yes > /dev/null)"
bash "$src/bench/shared_machine.sh" --reps 3 --build "$build"
echo "== effects: normal only, then the full model (1 thread)"
"$B" --steps 2000 --threads 1 --reps 3 --effects normal
"$B" --steps 2000 --threads 1 --reps 3 --effects full
echo "== large systems: R_agg/r1 = 30, then 70, per thread"
"$B" --radius 30 --steps 400 --threads 1 --reps 2 --fixed-threads
"$B" --radius 70 --steps 400 --threads 1 --reps 2 --fixed-threads
echo "== late in the collision: R_agg/r1 = 30 after 20000 steps"
"$B" --radius 30 --skip 20000 --steps 1000 --threads 1 --reps 2 --fixed-threads
echo "== time to an answer: R_agg/r1 = 30, 10 m/s, 2 threads"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
/usr/bin/time -f "wall %e s, user %U s" "$build/daemon/dustdemd" run "$src/examples/collision_r30_10ms.json" \
    --out "$out/r30" --threads 2 --quiet
echo "== end $(uptime)"
