#!/usr/bin/env bash
# bench/locality.sh -- what particle locality gains: bench_throughput with the
# grains in their creation order (--sort none) and renumbered in Morton order
# (--sort morton) -- and, with --orders "none morton random", in a fixed
# pseudo-random order (the worst case) -- at R_agg/r1 = 30 and a large size, one thread, fixed
# threads, early (from the start of the approach) and late (after --skip
# steps; the aggregates touch after about 370), one process at a time,
# interleaved none/morton, ROUNDS rounds.  Prints one line per run: size,
# phase, order, wall rate and per-CPU-second rate (particle-steps/s).
# Asserts nothing (docs/performance.md "Particle locality").
#
#   bash bench/locality.sh [--build DIR] [--large R] [--steps N] [--skip S] [--rounds K] [--orders LIST]
set -u
src=$(cd "$(dirname "$0")/.." && pwd)
build=$src/build large=70 steps=300 skip=1500 rounds=2 orders="none morton"
while [ $# -gt 0 ]; do
    case $1 in
    --build) build=$2; shift 2 ;;
    --large) large=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --skip) skip=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --orders) orders=$2; shift 2 ;;
    *) echo "locality: unknown option $1" >&2; exit 2 ;;
    esac
done
B=$build/bench/bench_throughput
[ -x "$B" ] || { echo "locality: $B not found: build first" >&2; exit 2; }
echo "== commit $(cd "$src" && git rev-parse --short HEAD 2> /dev/null || echo unknown); $(nproc) CPUs; $(uptime)"
printf '%-6s %-6s %-7s %-6s %-12s %-12s %s\n' R phase order round rate rate_cpu load1
for r in $(seq 1 "$rounds"); do
    for R in 30 "$large"; do
        for phase in early late; do
            for order in $orders; do
                extra=
                [ "$phase" = late ] && extra="--skip $skip"
                line=$("$B" --radius "$R" --steps "$steps" --threads 1 --reps 1 --fixed-threads --sort "$order" $extra |
                    awk '$1 == "1" && $2 == "1" {print $5, $10, $8}')
                printf '%-6s %-6s %-7s %-6s %-12s %-12s %s\n' "$R" "$phase" "$order" "$r" $line
            done
        done
    done
done
echo "== end $(uptime)"
