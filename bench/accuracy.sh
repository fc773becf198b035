#!/usr/bin/env bash
# accuracy.sh -- the accuracy-against-cost table: docs/accuracy.csv,
# docs/accuracy.md and docs/accuracy.png (see bench/accuracy/main.c for what each
# task measures).
#
#   bash bench/accuracy.sh [--quick] [--no-regime] [--jobs N] [--build DIR] [--out DIR] [--resume]
#
#   --quick    a few minutes: fewer touching phases, two small collisions;
#              writes to BUILD/accuracy-quick/ unless --out is given (the
#              committed docs/ hold the full table only)
#   --no-regime  leave out the tasks of the sticking/bouncing section (the
#              study's regime, issue 12: hours); its rows are kept from an
#              earlier run with --resume, else the section is left out
#   --jobs N   tasks run as N single-threaded processes at once (default 2);
#              cost is CPU time per process, so N does not change the figures
#   --build D  the CMake build folder (default ./build; configured and built
#              here when bench_accuracy is missing)
#   --out D    where the table goes (default docs/, or BUILD/accuracy-quick)
#   --resume   keep the raw results of a previous interrupted run and only
#              run the missing tasks
#
# The whole table takes about an hour on 2 cores (2026-12-17, AMD EPYC:
# 33 minutes for all but the sensitivity copies, 29 for those); the regime
# section (8 collisions at 4 steps and 2 schemes, two of them R_agg/r1 = 30
# at 5 and 10 m/s, and the sensitivity copies of the cases near the
# boundary) is most of it.  Needs gnuplot for the
# plot (the table is written without it).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=bench/lib.sh
. "$root/bench/lib.sh"
build=$root/build
quick=""
noreg=""
jobs=2
out=""
resume=0
args=()
while [ $# -gt 0 ]; do
    case "$1" in
    --quick) quick=--quick; args+=("$1") ;;
    --no-regime) noreg=--no-regime; args+=("$1") ;;
    --jobs) jobs=$2; args+=("$1" "$2"); shift ;;
    --build) build=$2; shift ;;
    --out) out=$2; shift ;;
    --resume) resume=1 ;;
    *) echo "usage: bash bench/accuracy.sh [--quick] [--no-regime] [--jobs N] [--build DIR] [--out DIR] [--resume]" >&2; exit 2 ;;
    esac
    shift
done
case "$build" in /*) ;; *) build=$PWD/$build ;; esac
if [ -z "$out" ]; then
    if [ -n "$quick" ]; then out=$build/accuracy-quick; else out=$root/docs; fi
fi
raw=$build/accuracy-raw${quick:+-quick}
bin=$build/bench/bench_accuracy

bench_build "$root" "$build" bench_accuracy "$jobs"
mkdir -p "$raw" "$out"
if [ "$resume" = 0 ]; then
    rm -f "$raw"/*.csv "$raw"/.*.tmp
fi

revision=$(bench_revision "$root" "$raw" "$resume" accuracy)

export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
todo=$("$bin" list $quick $noreg | while read -r t; do [ -e "$raw/${t// /_}.csv" ] || echo "$t"; done)
n=$(printf '%s\n' "$todo" | grep -c . || true)
echo "accuracy: $n tasks in $jobs processes, raw rows in $raw ($(date -u +%H:%M:%S) UTC)" >&2
start=$(date +%s)
status=0
if [ "$n" -gt 0 ]; then
    printf '%s\n' "$todo" | xargs -P "$jobs" -L 1 nice -n 19 "$bin" task --raw "$raw" $quick || status=$?
fi
echo "accuracy: tasks done in $(( $(date +%s) - start )) s (status $status)" >&2

machine=$(bench_machine)
"$bin" table --raw "$raw" --out "$out" $quick --machine "$machine" \
    --revision "$revision" --command "bash bench/accuracy.sh${args[*]:+ ${args[*]}}"

if command -v gnuplot >/dev/null; then
    gnuplot <<EOF
set terminal pngcairo size 1400,560 font ",11"
set output "$out/accuracy.png"
set datafile separator ","
set key autotitle columnhead
set logscale xy
set grid
set format y "10^{%L}"
set xlabel "cost: CPU seconds per simulated microsecond (R_{agg}/r_1 = 10-12 collisions, one thread)"
B(c) = (strcol(1) eq "boundary") ? column(c) : NaN
S(c) = (strcol(1) eq "substep") ? column(c) : NaN
set multiplot layout 1,2
set title "two-particle sticking threshold, worst touching phase"
set key bottom left
set ylabel "|threshold error| (%)"
plot "$out/accuracy.csv" using (B(21)):(abs(B(3))) with linespoints lw 2 pt 7 lc 1 title "boundary, undamped", \
     "" using (B(21)):(abs(B(6))) with linespoints lw 1 dt 2 pt 6 lc 1 title "boundary, viscous 0.05", \
     "" using (S(21)):(abs(S(3))) with linespoints lw 2 pt 5 lc 2 title "substep, undamped", \
     "" using (S(21)):(abs(S(6))) with linespoints lw 1 dt 2 pt 4 lc 2 title "substep, viscous 0.05", \
     "" using (B(21)):(abs(B(3))):(sprintf("h=%g", column(2))) with labels offset 0,1 notitle, \
     1 with lines lw 2 lc rgb "black" dt 2 title "1 % (default-step rule)"
set title "energy balance and aggregate outcomes"
set key top right
set ylabel "relative error"
plot "$out/accuracy.csv" using (B(21)):(B(13)) with linespoints lw 2 pt 7 lc 1 title "boundary: cluster E_{tot} drift, events", \
     "" using (S(21)):(S(13)) with linespoints lw 2 pt 5 lc 2 title "substep: cluster E_{tot} drift, events", \
     "" using (B(21)):(B(12)) with linespoints lw 1 pt 6 lc 1 dt 3 title "boundary: cluster, no events", \
     "" using (B(21)):(B(20)) with linespoints lw 1 pt 7 lc 3 title "boundary: collision energy drift", \
     "" using (S(21)):(S(20)) with linespoints lw 1 pt 5 lc 4 title "substep: collision energy drift", \
     "" using (B(21)):(B(16)) with linespoints lw 2 pt 9 lc 5 title "boundary: mean |df_{gro}| vs h = 0.005", \
     "" using (S(21)):(S(16)) with linespoints lw 2 pt 11 lc 6 title "substep: mean |df_{gro}| vs h = 0.005", \
     "" using (B(21)):(B(13)):(sprintf("h=%g", column(2))) with labels offset 0,1 notitle
unset multiplot
EOF
    echo "accuracy: wrote $out/accuracy.png" >&2
else
    echo "accuracy: gnuplot not found, no plot" >&2
fi
exit $status
