#!/usr/bin/env bash
# bench/vs_lammps.sh -- serial throughput of dustdem against LAMMPS
# (pair_style granular, JKR) on the benchmark collision: R_agg/r1 = 30,
# v = 10 m/s, h = 0.05, full model, no damping, both codes from the same
# initial state (bench_throughput --write-lammps writes it; the LAMMPS input
# is bench/lammps/collision.in).  The two run one after the other, K times
# (LAMMPS, dustdem, LAMMPS, dustdem, ...), each on one thread, and the script
# prints every figure with the load average before it, the medians, and the
# ratio dustdem/LAMMPS of the medians with the range of the per-round ratios.
# Each code's rate per CPU second of its process is printed too (LAMMPS's
# "% CPU use" line, dustdem's CLOCK_PROCESS_CPUTIME_ID): on a machine shared
# with other work, time-slicing inflates wall time, and the CPU-time ratio
# is the steadier of the two.
#
#   bash bench/vs_lammps.sh [--steps N] [--reps K] [--radius R] [--build DIR] [--install]
#
# LAMMPS is not a build or test dependency (CI does not install it):
# without `lmp` on the PATH the script says how to get it and exits 2;
# --install installs the Debian package `lammps` (29Sep2021 update 2 on
# Debian 12; needs root or sudo).
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
steps=2000
reps=3
radius=30
build="$src/build"
install=0
while [ $# -gt 0 ]; do
    case "$1" in
    --steps) steps=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --radius) radius=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --install) install=1; shift ;;
    *) echo "usage: bash bench/vs_lammps.sh [--steps N] [--reps K] [--radius R] [--build DIR] [--install]" >&2
       exit 2 ;;
    esac
done
bench="$build/bench/bench_throughput"
[ -x "$bench" ] || { echo "vs_lammps: $bench not found: build first (cmake --build build)" >&2; exit 2; }

if ! command -v lmp > /dev/null; then
    if [ "$install" -eq 1 ]; then
        sudo=""
        [ "$(id -u)" -eq 0 ] || sudo=sudo
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends lammps
    else
        echo "vs_lammps: LAMMPS (lmp) is not installed.  Install the Debian package: apt-get install lammps" >&2
        echo "           (or rerun with --install); it is not needed to build or test dustdem." >&2
        exit 2
    fi
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bench" --radius "$radius" --write-lammps "$tmp/scene.data" > /dev/null
echo "LAMMPS: $(lmp -h | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p')"
echo "dustdem: $(cd "$src" && git rev-parse --short HEAD 2> /dev/null || echo unknown), $bench"
echo "scene: R_agg/r1 = $radius, v = 10 m/s, h = 0.05, full model, no damping; $steps steps from the same state; $reps rounds"

lmp_rates=()
dd_rates=()
for round in $(seq 1 "$reps"); do
    load=$(cut -d' ' -f1 /proc/loadavg)
    OMP_NUM_THREADS=1 lmp -in "$src/bench/lammps/collision.in" -var data "$tmp/scene.data" -var steps "$steps" \
        -log none -screen "$tmp/lmp.out" -nocite > /dev/null
    l=$(awk '/^Loop time of/ { printf "%.6g", $9 * $12 / $4 }' "$tmp/lmp.out")
    lc=$(awk '/^Loop time of/ { r = $9 * $12 / $4 } /% CPU use/ { c = $1 + 0 } END { if (c > 0) printf "%.6g", r * 100 / c }' "$tmp/lmp.out")
    [ -n "$l" ] || { echo "vs_lammps: no 'Loop time' line from LAMMPS:" >&2; tail -20 "$tmp/lmp.out" >&2; exit 1; }
    echo "round $round  LAMMPS   $l particle-steps/s, $lc per CPU second  (load $load)"
    load=$(cut -d' ' -f1 /proc/loadavg)
    line=$("$bench" --radius "$radius" --steps "$steps" --threads 1 | grep '^summary threads 1:')
    d=$(echo "$line" | awk '{ print $5 }')
    dc=$(echo "$line" | awk '{ print $NF }')
    [ -n "$d" ] || { echo "vs_lammps: bench_throughput failed" >&2; exit 1; }
    echo "round $round  dustdem  $d particle-steps/s, $dc per CPU second  (load $load)"
    lmp_rates+=("$l $lc")
    dd_rates+=("$d $dc")
done

printf '%s\n' "${lmp_rates[@]}" > "$tmp/l"
printf '%s\n' "${dd_rates[@]}" > "$tmp/d"
paste "$tmp/d" "$tmp/l" | awk '
    function median(a, n,   i, j, t) {
        for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
        return n % 2 ? a[(n + 1) / 2] : 0.5 * (a[n / 2] + a[n / 2 + 1])
    }
    { n++; d[n] = $1; dc[n] = $2; l[n] = $3; lc[n] = $4
      r = $1 / $3; if (n == 1 || r < rmin) rmin = r; if (n == 1 || r > rmax) rmax = r
      rc = $2 / $4; if (n == 1 || rc < cmin) cmin = rc; if (n == 1 || rc > cmax) cmax = rc }
    END {
        md = median(d, n); ml = median(l, n); mdc = median(dc, n); mlc = median(lc, n)
        printf "median: dustdem %.4g, LAMMPS %.4g particle-steps/s; per CPU second %.4g and %.4g\n", md, ml, mdc, mlc
        printf "ratio dustdem/LAMMPS: %.2f wall (per round %.2f .. %.2f), %.2f CPU time (%.2f .. %.2f)\n",
               md / ml, rmin, rmax, mdc / mlc, cmin, cmax
    }'
