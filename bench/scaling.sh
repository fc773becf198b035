#!/usr/bin/env bash
# bench/scaling.sh -- throughput against thread count and system size: the
# table of docs/performance.md (threads 1, 2, 4, 8, 16 at R_agg/r1 = 30 and
# 70 on a 16-core node).  For each round, each radius and each thread count
# (interleaved: round 1 all radii, round 2 all radii, ...) one bench_throughput
# run, v = 10 m/s, h = 0.05, full model.  Prints every run, then per radius
# and thread count the median particle-steps/s, the speed-up over one thread,
# the parallel efficiency, and the per-thread rate relative to the smallest
# radius at the same thread count (target: >= 0.85 for R_agg/r1 = 70).
#
#   bash bench/scaling.sh [--radii 30,70] [--threads 1,2,4,8,16] [--reps 2]
#                         [--skip S] [--build DIR]
#
# --skip S times the steps after the first S (late in the collision, the
# particles moved from their lattice order); the default 0 times the approach
# and the impact.  Steps timed per run: 1000 at R_agg/r1 <= 40, else about
# 2e7 / N (N particles).  On the 16-core node the default set takes about
# two minutes; nothing else should run there meanwhile.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
radii=30,70
threads=1,2,4,8,16
reps=2
skip=0
build="$src/build"
while [ $# -gt 0 ]; do
    case "$1" in
    --radii) radii=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --skip) skip=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "usage: bash bench/scaling.sh [--radii 30,70] [--threads 1,2,4,8,16] [--reps K] [--skip S] [--build DIR]" >&2
       exit 2 ;;
    esac
done
bench="$build/bench/bench_throughput"
[ -x "$bench" ] || { echo "scaling: $bench not found: build first (cmake --build build)" >&2; exit 2; }
echo "dustdem $(cd "$src" && git rev-parse --short HEAD 2> /dev/null || echo unknown); $(nproc) CPUs: $(lscpu | sed -n 's/^Model name: *//p')"
echo "radii $radii, threads $threads, $reps rounds, skip $skip; $(uptime)"
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for round in $(seq 1 "$reps"); do
    for r in ${radii//,/ }; do
        # about 2e7 particle-steps per run: N = 2 * 0.4 * r^3 particles
        steps=$(awk -v r="$r" 'BEGIN { n = 0.8 * r * r * r; s = int(2e7 / n); if (r <= 40 || s > 1000) s = 1000; if (s < 50) s = 50; print s }')
        "$bench" --radius "$r" --threads "$threads" --steps "$steps" --skip "$skip" |
            awk -v r="$r" -v round="$round" '$1 ~ /^[0-9]+$/ && NF == 10 { print r, $1, round, $5, $8; fflush() }
                 /simd level/ { print "# R_agg/r1 = " r ", simd " $3 > "/dev/stderr" }
                 /every run bitwise equal/ && !/yes/ { print "# R_agg/r1 = " r ": runs differ!" > "/dev/stderr" }' |
            tee -a "$out" | awk '{ printf "R_agg/r1 %-4s threads %-3s round %s: %s particle-steps/s (load %s)\n", $1, $2, $3, $4, $5 }'
    done
done
echo
awk '
    function median(list,   n, a, i, j, t) {
        n = split(list, a, " ")
        for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
        return n % 2 ? a[(n + 1) / 2] : 0.5 * (a[n / 2] + a[n / 2 + 1])
    }
    { key = $1 " " $2; v[key] = v[key] " " $4; if (!($1 in seenr)) { seenr[$1] = 1; rs[++nr] = $1 }
      if (!($2 in seent)) { seent[$2] = 1; ts[++nt] = $2 } }
    END {
        printf "%-9s %-8s %-18s %-9s %-11s %s\n", "R_agg/r1", "threads", "particle-steps/s", "speed-up", "efficiency",
               "per thread vs R_agg/r1 " rs[1]
        for (i = 1; i <= nr; i++) for (j = 1; j <= nt; j++) {
            k = rs[i] " " ts[j]; if (!(k in v)) continue
            m = median(v[k]); m1 = median(v[rs[i] " " ts[1]]); m0 = median(v[rs[1] " " ts[j]])
            printf "%-9s %-8s %-18.4g %-9.2f %-11.2f %.2f\n", rs[i], ts[j], m, m / m1, (m / m1) * ts[1] / ts[j], m / m0
        }
    }' "$out"
