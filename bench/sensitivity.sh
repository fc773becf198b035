#!/bin/bash
# bench/sensitivity.sh -- what moves the sticking fraction (issue 19; docs/sensitivity.md).
#
# Runs every campaign of examples/campaigns/sensitivity/ (one per set-up choice, each
# 24 independent aggregate pairs at the point of docs/sensitivity.md), then writes the table
# of docs/sensitivity.md (between its "BEGIN generated" and "END generated" lines),
# docs/sensitivity.csv and the figure docs/sensitivity.png.
#
#   bash bench/sensitivity.sh [--runs-only | --table-only] [--only VARIANT] [VARIANT ...]
#
# VARIANT: a campaign file's base name (default, damping, ...); none: every file, default first.
# --only VARIANT: run that variant's runs alone, then write the table of every variant (or of
# the VARIANTs given), so a campaign file added later (e.g. touching_relaxed.json) becomes one
# more row without rerunning the others: bash bench/sensitivity.sh --only touching_relaxed.
# The runs go to $SENS_OUT (default out/sensitivity/VARIANT/<run-id>), are expanded with
# `dustdemd campaign expand` and run with `dustdemd run`, at most $SENS_JOBS (default 1) at once,
# under nice -n 10.  Resumable: a run with a result.json is skipped, an interrupted one resumes
# from its checkpoint (--resume-or-start); a campaign file changed since its runs were expanded
# is refused by the expand (use another SENS_OUT).  The table is written from whatever results exist;
# a variant with fewer finished runs than its campaign says so.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dustdemd=${DUSTDEMD:-$root/build/daemon/dustdemd}
out=${SENS_OUT:-$root/out/sensitivity}
jobs=${SENS_JOBS:-1}
campaigns=$root/examples/campaigns/sensitivity
mode=all
case "${1:-}" in
    --one)  # one run (the worker of the runs phase): DIR
        d=$2
        [ -x "$dustdemd" ] || exit 2
        if ! /usr/bin/time -f "%U %S" -o "$d/cpu.part" nice -n 10 "$dustdemd" run "$d/scene.json" \
                --out "$d" --resume-or-start > "$d/run.log" 2>&1; then
            echo "bench/sensitivity.sh: run $d failed (see $d/run.log)" >&2
            exit 0
        fi
        prev=$(cat "$d/cpu_seconds" 2>/dev/null || echo 0)
        read -r u s < "$d/cpu.part"
        awk -v a="$prev" -v b="$u" -v c="$s" 'BEGIN { printf "%.2f\n", a + b + c }' > "$d/cpu_seconds"
        rm -f "$d/cpu.part"
        exit 0 ;;
esac
only=""
while [ $# -gt 0 ]; do
    case "$1" in
        --runs-only) mode=runs; shift ;;
        --table-only) mode=table; shift ;;
        --only)
            [ $# -ge 2 ] || { echo "bench/sensitivity.sh: --only needs a VARIANT" >&2; exit 2; }
            only=$2; shift 2 ;;
        --*) echo "bench/sensitivity.sh: unknown option $1" >&2; exit 2 ;;
        *) break ;;
    esac
done
[ -x "$dustdemd" ] || { echo "bench/sensitivity.sh: $dustdemd is not executable (build first)" >&2; exit 2; }

# The order of the table: the default first, then the choices as issue 19 lists them.
order="default damping cut_whole hcp touching_relaxed touching_unrelaxed timestep"
if [ $# -gt 0 ]; then
    variants="$*"
else
    variants=""
    for v in $order; do [ -f "$campaigns/$v.json" ] && variants="$variants $v"; done
    for f in "$campaigns"/*.json; do
        v=$(basename "$f" .json)
        case " $order " in *" $v "*) ;; *) variants="$variants $v" ;; esac
    done
fi

# the table compares every row with the default's: it comes first (and is run if it is missing)
[ "$mode" = runs ] || variants="default $(printf '%s\n' $variants | awk '$0 != "default"' | tr '\n' ' ')"
run_variants=$variants
if [ -n "$only" ]; then
    [ -f "$campaigns/$only.json" ] || { echo "bench/sensitivity.sh: no campaign $campaigns/$only.json" >&2; exit 2; }
    run_variants=$only
    case " $variants " in *" $only "*) ;; *) variants="$variants $only" ;; esac
fi

if [ "$mode" != table ]; then
    todo=$(mktemp)
    trap 'rm -f "$todo"' EXIT
    for v in $run_variants; do
        [ -f "$campaigns/$v.json" ] || { echo "bench/sensitivity.sh: no campaign $campaigns/$v.json" >&2; exit 2; }
        "$dustdemd" campaign expand "$campaigns/$v.json" --out "$out/$v" >/dev/null
        while read -r id; do
            [ -f "$out/$v/$id/result.json" ] || printf '%s\n' "$out/$v/$id" >> "$todo"
        done < "$out/$v/runs.txt"
    done
    echo "bench/sensitivity.sh: $(wc -l < "$todo") runs to do, $jobs at a time" >&2
    # A run's CPU time (user + system, s) goes to DIR/cpu_seconds (result.json has only the
    # wall time, which counts the other processes of a shared machine); a resumed run adds its
    # parts.
    xargs -a "$todo" -r -P "$jobs" -n 1 bash "$root/bench/sensitivity.sh" --one
fi

if [ "$mode" != runs ]; then
    python3 "$root/bench/sensitivity_stats.py" --campaigns "$campaigns" --runs "$out" \
        --md "$root/docs/sensitivity.md" --csv "$root/docs/sensitivity.csv" \
        --plot-data "$out/plot.dat" $variants
    if command -v gnuplot >/dev/null; then
        set -- $(awk '!/^#/ { n++; if (n == 1) { lo = $4; hi = $5 } } END { print n, lo, hi }' "$out/plot.dat")
        read -r phi vel < <(python3 -c 'import json, sys
s = json.load(open(sys.argv[1]))["scene"]["setup"]
print(s["aggregate"]["filling_factor"], s["relative_velocity"])' "$campaigns/default.json")
        gnuplot -e "datafile='$out/plot.dat'; outfile='$root/docs/sensitivity.png'; nvar=$1; band_lo=$2; band_hi=$3; phi='$phi'; vel='$vel'" \
            "$root/bench/sensitivity.gp"
    else
        echo "bench/sensitivity.sh: gnuplot missing; docs/sensitivity.png not rewritten" >&2
        exit 1
    fi
fi
