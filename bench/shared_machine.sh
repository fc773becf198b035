#!/usr/bin/env bash
# bench/shared_machine.sh -- --threads 2 against --threads 1 while another
# CPU-bound process runs (`yes > /dev/null`, started and stopped here), on
# the benchmark collision (R_agg/r1 = 30, v = 10 m/s, h = 0.05, full model).
# Rounds alternate 1 and 2 threads; each line carries the load average
# before it; the closing lines give the medians and the ratio 2/1 (target:
# >= 1, never slower).  No OMP_WAIT_POLICY or other setting is needed: the
# engine's threads spin briefly and then sleep (core/engine/pool.h), and by default
# it runs on one thread while that is faster (the throttle, dust.h
# fixed_threads); --fixed-threads measures the team alone.
#
#   bash bench/shared_machine.sh [--steps N] [--reps K] [--hogs H] [--fixed-threads] [--build DIR]
#
# --hogs H starts H competing processes instead of one.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
steps=1000
reps=3
hogs=1
fixed=""
build="$src/build"
while [ $# -gt 0 ]; do
    case "$1" in
    --steps) steps=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --hogs) hogs=$2; shift 2 ;;
    --fixed-threads) fixed=--fixed-threads; shift ;;
    --build) build=$2; shift 2 ;;
    *) echo "usage: bash bench/shared_machine.sh [--steps N] [--reps K] [--hogs H] [--fixed-threads] [--build DIR]" >&2
       exit 2 ;;
    esac
done
bench="$build/bench/bench_throughput"
[ -x "$bench" ] || { echo "shared_machine: $bench not found: build first (cmake --build build)" >&2; exit 2; }
hog_pids=()
stop_hogs() {
    for p in "${hog_pids[@]}"; do kill "$p" 2> /dev/null || true; done
}
trap stop_hogs EXIT
echo "dustdem $(cd "$src" && git rev-parse --short HEAD 2> /dev/null || echo unknown); $(nproc) CPUs; before: $(uptime)"
for _ in $(seq 1 "$hogs"); do
    yes > /dev/null &
    hog_pids+=($!)
done
sleep 1
out=$(mktemp)
trap 'stop_hogs; rm -f "$out"' EXIT
for round in $(seq 1 "$reps"); do
    for t in 1 2; do
        "$bench" --steps "$steps" --threads "$t" $fixed |
            awk -v t="$t" -v round="$round" '$1 == t && NF == 10 { print t, round, $5, $8, $9; fflush() }' |
            tee -a "$out" | awk '{ printf "round %s  --threads %s  %s particle-steps/s  (load %s, %s steps on one thread)\n", $2, $1, $3, $4, $5 }'
    done
done
awk '
    function median(list,   n, a, i, j, t) {
        n = split(list, a, " ")
        for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
        return n % 2 ? a[(n + 1) / 2] : 0.5 * (a[n / 2] + a[n / 2 + 1])
    }
    { v[$1] = v[$1] " " $3 }
    END {
        m1 = median(v[1]); m2 = median(v[2])
        printf "median: --threads 1 %.4g, --threads 2 %.4g particle-steps/s; ratio 2/1 = %.2f\n", m1, m2, m2 / m1
    }' "$out"
