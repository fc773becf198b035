#!/usr/bin/env bash
# bench/node_targets.sh -- every target of docs/performance.md "Speed on one
# node" (issues 10 and 22) in one run, one after the other (about 10 minutes
# on 2 idle cores): dustdem against LAMMPS, 1 vs 2 threads, 1 vs 2 threads
# beside a CPU-bound process (every round), normal-only against the full
# model (interleaved rounds), R_agg/r1 = 30, 50 and 70 per thread early and
# late in the collision on one thread (bench/projection.sh, which also gives
# the cost model's projection of the 220-run study) and on two, and the time
# to a decided R_agg/r1 = 30, 10 m/s collision on 2 threads.  Prints
# figures; asserts nothing.  Needs LAMMPS (`apt-get install lammps`) for the
# first part.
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
echo "== effects: normal only against the full model (1 thread, fixed threads, 2000 steps, 3 interleaved rounds)"
eff=$(mktemp)
for round in 1 2 3; do
    for e in normal full; do
        "$B" --steps 2000 --threads 1 --fixed-threads --effects "$e" |
            awk -v e="$e" -v r="$round" '$1 == "1" && NF == 10 { print e, r, $5, $10, $8; fflush() }' | tee -a "$eff" |
            awk '{ printf "round %s  %-6s %s particle-steps/s wall, %s per CPU second (load %s)\n", $2, $1, $3, $4, $5 }'
    done
done
awk '{ if ($1 == "normal") { n[$2] = $3; nc[$2] = $4 } else { f[$2] = $3; fc[$2] = $4 } }
     END { for (r in n) printf "round %s: normal / full per step %.2f wall, %.2f per CPU second\n", r, n[r] / f[r], nc[r] / fc[r] }' "$eff" | sort
rm -f "$eff"
echo "== large systems, one thread: R_agg/r1 = 30, 50, 70 early and late (after 1500 steps), and the study's projection"
bash "$src/bench/projection.sh" --reps 2 --late-reps 1 --build "$build"
echo "== large systems, two threads: R_agg/r1 = 30, then 70 (400 steps, fixed threads), per thread"
"$B" --radius 30 --steps 400 --threads 2 --reps 1 --fixed-threads | grep summary
"$B" --radius 70 --steps 400 --threads 2 --reps 1 --fixed-threads | grep summary
echo "== time to an answer: R_agg/r1 = 30, 10 m/s, 2 threads"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
/usr/bin/time -f "wall %e s, user %U s" "$build/daemon/dustdemd" run "$src/examples/collision_r30_10ms.json" \
    --out "$out/r30" --threads 2 --quiet
echo "== end $(uptime)"
