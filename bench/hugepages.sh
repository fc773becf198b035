#!/usr/bin/env bash
# bench/hugepages.sh -- what transparent huge pages for the engine's large
# arrays gain (core/engine/mem.h): bench_throughput with the advice
# (default) and without it (DUST_HUGEPAGES=0), at R_agg/r1 = 30 and a large
# size, one thread, fixed threads, one process per run, interleaved on/off,
# ROUNDS rounds.  Prints one line per run (size, pages, round, wall rate and
# per-CPU-second rate in particle-steps/s, the state hash, which must not
# change) and the mean per-CPU-second ratio on/off per size.  Asserts
# nothing (docs/performance.md "Huge pages").  The kernel grants huge pages
# only when /sys/kernel/mm/transparent_hugepage/enabled is "madvise" or
# "always" (with "always" the off runs get them too).
#
#   bash bench/hugepages.sh [--build DIR] [--large R] [--steps N] [--rounds K]
set -u
src=$(cd "$(dirname "$0")/.." && pwd)
build=$src/build large=70 steps=300 rounds=3
while [ $# -gt 0 ]; do
    case $1 in
    --build) build=$2; shift 2 ;;
    --large) large=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    *) echo "hugepages: unknown option $1" >&2; exit 2 ;;
    esac
done
B=$build/bench/bench_throughput
[ -x "$B" ] || { echo "hugepages: $B not found: build first" >&2; exit 2; }
thp=$(cat /sys/kernel/mm/transparent_hugepage/enabled 2> /dev/null || echo unknown)
echo "== commit $(cd "$src" && git rev-parse --short HEAD 2> /dev/null || echo unknown); $(nproc) CPUs; THP: $thp; $(uptime)"
printf '%-6s %-6s %-6s %-12s %-12s %s\n' R pages round rate rate_cpu state_hash
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
for r in $(seq 1 "$rounds"); do
    for R in 30 "$large"; do
        for pages in huge small; do
            env=
            [ "$pages" = small ] && env=DUST_HUGEPAGES=0
            out=$(env $env "$B" --radius "$R" --steps "$steps" --threads 1 --reps 1 --fixed-threads 2>&1)
            rates=$(echo "$out" | awk '$1 == "1" && $2 == "1" {print $5, $10}')
            hash=$(echo "$out" | awk '/^state hash/ {sub(/;$/, "", $3); print $3; exit}')
            printf '%-6s %-6s %-6s %-12s %-12s %s\n' "$R" "$pages" "$r" $rates "$hash" | tee -a "$tmp"
        done
    done
done
awk '{s[$1 " " $2] += $5; n[$1 " " $2]++}
     END {for (k in s) {split(k, a, " "); if (a[2] == "huge") r[a[1]] = s[k] / n[k]; else q[a[1]] = s[k] / n[k]}
          for (R in r) if (q[R] > 0) printf "R_agg/r1 = %s: huge / small per CPU second %.3f\n", R, r[R] / q[R]}' "$tmp" | sort -t= -k2 -n
echo "== end $(uptime)"
