#!/usr/bin/env bash
# bench/projection.sh -- the rates the size study's cost depends on, measured
# side by side (interleaved, one process at a time), and the cost model's
# prediction for the whole 220-run study (examples/campaigns/size-study.json)
# from them.  Prints figures; asserts nothing.
#
#   bash bench/projection.sh [--reps K] [--late-reps L] [--skip S] [--steps N]
#                            [--decide D] [--build DIR]
#
# Rates: bench_throughput, one thread, fixed threads, full model, v = 10 m/s,
# N steps (400) at R_agg/r1 = 30, 50, 70: "early" from the start of the
# approach, "late" after S untimed steps (1500: the aggregates touch after
# about 370).  K rounds of the early runs (2), L of the late ones (1, 0 for
# none), each round 30, 50, 70 in turn.  Each figure is the median wall rate
# and the median rate per CPU second of the process (on a shared machine the
# process gets less than a core: the CPU rate is what a core of its own gives,
# less what the neighbours take from its caches and memory bandwidth).
#
# The model (docs/model.md §17, the law of the server's cost model, wall =
# k N steps): a run of R_agg/r1 = R at v stops at its decision, D T_R after
# the start (D = 2.15: the mean of the 8 cases at phi = 0.4 of
# docs/stopping.md, 2.02-2.46, measured at R_agg/r1 = 20-30 and assumed for
# 30-70), plus the approach (gap 0.5 r1: 0.5/R T_R); T_R = R r1 / v is
# 2.56e4 t_c x (R/70)/v at r1 = 0.1 um (ice), so 5.12e5 (R/70)/v steps per
# T_R at h = 0.05; N = 2 x the CPE aggregate's particles (21 600, 51 200,
# 100 000, 172 800, 274 400); 11 velocities 10^(i/10) m/s (sum of 1/v
# 4.476) and 4 runs each.  Sizes 40 and 60 take the rate interpolated
# linearly in R between the measured ones; the late rate is used (a run
# spends nearly all its steps after the touch).  One job per core, each at
# the one-thread rate measured here (no slowdown from sharing the memory
# bandwidth assumed), the jobs spread evenly: wall = work / (cores x rate).
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
build="$src/build"
reps=2
late_reps=1
skip=1500
steps=400
decide=2.15
while [ $# -gt 0 ]; do
    case "$1" in
    --reps) reps=$2; shift 2 ;;
    --late-reps) late_reps=$2; shift 2 ;;
    --skip) skip=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --decide) decide=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "usage: bash bench/projection.sh [--reps K] [--late-reps L] [--skip S] [--steps N] [--decide D] [--build DIR]" >&2
       exit 2 ;;
    esac
done
B="$build/bench/bench_throughput"
[ -x "$B" ] || { echo "projection: $B not found: build first" >&2; exit 2; }
out=$(mktemp)
trap 'rm -f "$out"' EXIT
echo "dustdem $(cd "$src" && git rev-parse --short HEAD 2> /dev/null || echo unknown); $(nproc) CPUs; before: $(uptime)"
run() { # phase R skip
    "$B" --radius "$2" --skip "$3" --steps "$steps" --threads 1 --fixed-threads |
        awk -v ph="$1" -v R="$2" '$1 == "1" && NF == 10 { print ph, R, $5, $10, $8; fflush() }' | tee -a "$out" |
        awk '{ printf "%-5s R_agg/r1 = %s: %s particle-steps/s wall, %s per CPU second (load %s)\n", $1, $2, $3, $4, $5 }'
}
for _ in $(seq 1 "$reps"); do
    for R in 30 50 70; do run early "$R" 0; done
done
for _ in $(seq 1 "$late_reps"); do
    for R in 30 50 70; do run late "$R" "$skip"; done
done
echo "after: $(uptime)"
awk -v D="$decide" '
    function median(list,   n, a, i, j, t) {
        n = split(list, a, " ")
        for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
        return n % 2 ? a[(n + 1) / 2] : 0.5 * (a[n / 2] + a[n / 2 + 1])
    }
    { w[$1 " " $2] = w[$1 " " $2] " " $3; c[$1 " " $2] = c[$1 " " $2] " " $4 }
    END {
        for (k in w) { mw[k] = median(w[k]); mc[k] = median(c[k]) }
        printf "\nmedians, particle-steps/s per thread (wall | per CPU second):\n"
        split("early late", P, " ")
        for (p = 1; p <= 2; p++) {
            ph = P[p]
            if (!((ph " 30") in mw)) continue
            printf "  %-5s R30 %.3g | %.3g   R50 %.3g | %.3g   R70 %.3g | %.3g   R70/R30 %.2f | %.2f\n", ph,
                mw[ph " 30"], mc[ph " 30"], mw[ph " 50"], mc[ph " 50"], mw[ph " 70"], mc[ph " 70"],
                mw[ph " 70"] / mw[ph " 30"], mc[ph " 70"] / mc[ph " 30"]
        }
        ph = ("late 30" in mw) ? "late" : "early"
        N[30] = 21600; N[40] = 51200; N[50] = 100000; N[60] = 172800; N[70] = 274400
        sinv = 0
        for (i = 0; i <= 10; i++) sinv += 1.0 / (10 ^ (i / 10))
        total_w = 0; cpu_s = 0; wall_s = 0
        printf "\nthe study (%s rates; decision at %.2f T_R; %d runs):\n", ph, D, 220
        for (R = 30; R <= 70; R += 10) {
            lo = R <= 50 ? 30 : 50; hi = lo + 20
            f = (R - lo) / 20
            rc = (1 - f) * mc[ph " " lo] + f * mc[ph " " hi]
            rw = (1 - f) * mw[ph " " lo] + f * mw[ph " " hi]
            steps_1ms = (D + 0.5 / R) * 5.12e5 * (R / 70)   # steps to the decision at 1 m/s
            work = N[R] * 4 * steps_1ms * sinv
            total_w += work; cpu_s += work / rc; wall_s += work / rw
            printf "  R_agg/r1 = %d: N %d, %.3g particle-steps, %.3g core-days at %.3g per CPU s\n",
                R, N[R], work, work / rc / 86400, rc
            share[R] = work / rc
        }
        printf "  (shares of the core time: R30 %.0f %%, R40 %.0f %%, R50 %.0f %%, R60 %.0f %%, R70 %.0f %%)\n",
            100 * share[30] / cpu_s, 100 * share[40] / cpu_s, 100 * share[50] / cpu_s, 100 * share[60] / cpu_s,
            100 * share[70] / cpu_s
        printf "  total %.3g particle-steps = %.1f core-days at the per-CPU-second rates (%.1f at the loaded wall rates)\n",
            total_w, cpu_s / 86400, wall_s / 86400
        printf "  this machine, 2 cores (2 workers x 1 thread): %.1f days\n", cpu_s / 86400 / 2
        printf "  one 16-core node at these per-core rates (16 workers x 1 thread): %.1f days\n", cpu_s / 86400 / 16
        printf "  every run undecided (to t_max = t_touch + 10 T_R): x %.2f\n", (10 + 0.5 / 50) / (D + 0.5 / 50)
    }' "$out"
