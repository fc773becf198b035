#!/usr/bin/env bash
# stopping.sh -- the stopping rule against full-length runs: docs/stopping.csv
# and docs/stopping.md (see bench/stopping.c for what each case measures).
#
#   bash bench/stopping.sh [--quick] [--jobs N] [--build DIR] [--out DIR] [--raw DIR] [--resume]
#                          [--only REGEX] [--add-run DIR SCENE]...
#
#   --quick    two R_agg/r1 = 8 cases, a minute; writes to BUILD/stopping-quick/
#              unless --out is given (the committed docs/ hold the full set only)
#   --jobs N   cases run as N single-threaded processes at once (default 2)
#   --build D  the CMake build folder (default ./build; configured and built
#              here when bench_stopping is missing)
#   --out D    where the table goes (default docs/, or BUILD/stopping-quick)
#   --raw D    where the rows and per-check traces go (default BUILD/stopping-raw)
#   --resume   keep the rows of a previous interrupted run and only run the
#              missing cases
#   --only RE  run only the cases whose line in `bench_stopping list`
#              ("R PHI V SEED", e.g. '^20 0.4 ') matches the extended regex RE;
#              the table keeps the other cases' rows from OUT/stopping.csv
#              (each with the source it was run at), so adding cases does not
#              rerun the old ones
#   --add-run DIR SCENE
#              take the decision and the end of a collision run by
#              `dustdemd run SCENE --out DIR` with "stop": {"when_decided":
#              false} from DIR/result.json (and DIR/diagnostics.csv: when the
#              contacts between the two aggregates' particles last changed)
#              into OUT/stopping_runs.csv (the
#              page's second table; a row of the same case is replaced), run
#              no case and rewrite the page from the kept rows
#
# The full set (28 collisions, each to t_touch + 10 T_R) takes about 5500 CPU
# seconds by the table's own sum (the 22 at phi >= 0.5: 4140 s; the 6 at
# phi = 0.4: 1390 s); 50 minutes on 2 otherwise idle cores.  Processes run at
# nice 19.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
# shellcheck source=bench/lib.sh
. "$root/bench/lib.sh"
build=$root/build
quick=""
jobs=2
out=""
raw=""
resume=0
only=""
addruns=()
args=()
while [ $# -gt 0 ]; do
    case "$1" in
    --quick) quick=--quick; args+=("$1") ;;
    --jobs) jobs=$2; args+=("$1" "$2"); shift ;;
    --build) build=$2; shift ;;
    --out) out=$2; shift ;;
    --raw) raw=$2; shift ;;
    --resume) resume=1 ;;
    --only) only=$2; args+=("$1" "'$2'"); shift ;;
    --add-run) addruns+=("$2" "$3"); args+=("$1" "$2" "$3"); shift 2 ;;
    *) echo "usage: bash bench/stopping.sh [--quick] [--jobs N] [--build DIR] [--out DIR] [--raw DIR] [--resume]" \
            "[--only REGEX] [--add-run DIR SCENE]..." >&2
       exit 2 ;;
    esac
    shift
done
case "$build" in /*) ;; *) build=$PWD/$build ;; esac
if [ -z "$out" ]; then
    if [ -n "$quick" ]; then out=$build/stopping-quick; else out=$root/docs; fi
fi
[ -n "$raw" ] || raw=$build/stopping-raw${quick:+-quick}
bin=$build/bench/bench_stopping

bench_build "$root" "$build" bench_stopping "$jobs"
mkdir -p "$raw/trace" "$out"

# --add-run: one row of OUT/stopping_runs.csv per run folder, from result.json
runs_header=radius,phi,v,seed,n_total,n_target,n_projectile,t_r,t_touch,t_max,steps_full,wall_full,nlar_full,class_full,dec,dec_step,dec_t,dec_nlar,dec_class,between_last,scene
if [ ${#addruns[@]} -gt 0 ]; then
    [ -n "$quick" ] && { echo "stopping: --add-run writes the full table, not --quick" >&2; exit 2; }
    runs=$out/stopping_runs.csv
    [ -s "$runs" ] || echo "$runs_header" > "$runs"
    for ((i = 0; i < ${#addruns[@]}; i += 2)); do
        dir=${addruns[i]} scene=${addruns[i+1]}
        case "$scene" in "$root"/*) scene=${scene#"$root"/} ;; esac
        # the last diagnostics row at which the count of contacts between
        # target- and projectile-origin particles changed (bridges made or broken)
        between=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "t") ct = i; if ($i == "contacts_between") cb = i }; next }
                           $cb != last { t = $ct; last = $cb } END { if (!cb) exit 1; print t }' "$dir/diagnostics.csv") ||
            { echo "stopping: no contacts_between in $dir/diagnostics.csv" >&2; exit 1; }
        row=$(jq -r --arg scene "$scene" --arg between "$between" '
            if .stopped_because != "max_time" or .scene.stop.when_decided != false then
                error("not run to max_time with when_decided false") else . end
            | .scene as $s | ($s.setup.crossing_radius / $s.setup.relative_velocity) as $tr
            | [$s.setup.aggregate.radius_over_r1, $s.setup.aggregate.filling_factor, $s.setup.relative_velocity,
               $s.setup.seed, .n_total, .n_target, .n_projectile, $tr, ($s.stop.min_time - 2 * $tr), $s.stop.max_time,
               .steps, .wall_seconds, .n_largest, .outcome,
               (if .decision then 1 else 0 end), (.decision.step // 0), (.decision.time // -1),
               (.decision.n_largest // 0), (.decision.outcome // "-"), $between, $scene]
            | map(tostring) | join(",")' "$dir/result.json") || { echo "stopping: cannot read $dir/result.json" >&2; exit 1; }
        key=$(printf '%s\n' "$row" | cut -d, -f1-4)
        { head -n 1 "$runs"; tail -n +2 "$runs" | awk -F, -v k="$key" '$1","$2","$3","$4 != k'; echo "$row"; } > "$runs.tmp"
        mv "$runs.tmp" "$runs"
        echo "stopping: $dir -> $runs: $row" >&2
    done
    only='^$' # no case: the page from the kept rows
fi
if [ "$resume" = 0 ] && [ ${#addruns[@]} -eq 0 ]; then
    rm -f "$raw"/*.csv "$raw"/.*.tmp "$raw"/trace/*.csv "$raw"/trace/.*.tmp
fi
revision=$(bench_revision "$root" "$raw" "$resume" stopping)

export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
todo=$("$bin" list $quick | { if [ -n "$only" ]; then grep -E -e "$only" || true; else cat; fi; } |
    while read -r r p v s; do [ -e "$raw/${r}_${p}_${v}_${s}.csv" ] || echo "$r $p $v $s"; done)
n=$(printf '%s\n' "$todo" | grep -c . || true)
echo "stopping: $n cases in $jobs processes, rows in $raw ($(date -u +%H:%M:%S) UTC)" >&2
start=$(date +%s)
status=0
if [ "$n" -gt 0 ]; then
    printf '%s\n' "$todo" | xargs -P "$jobs" -L 1 nice -n 19 "$bin" task --raw "$raw" || status=$?
fi
echo "stopping: cases done in $(( $(date +%s) - start )) s (status $status)" >&2

machine=$(bench_machine)
keep=()
if [ -n "$only" ]; then
    # the rows of the cases not run now, from the table's last version;
    # raw rows of cases outside --only are not this run's: set them aside
    if [ -s "$out/stopping.csv" ]; then
        cp "$out/stopping.csv" "$raw/keep.csv.tmp"
        keep=("$raw/keep.csv.tmp")
    fi
    "$bin" list $quick | { grep -E -v -e "$only" || true; } | while read -r r p v s; do
        f=$raw/${r}_${p}_${v}_${s}.csv
        if [ -e "$f" ]; then mkdir -p "$raw/aside"; mv "$f" "$raw/aside/"; fi
    done
fi
"$bin" table --raw "$raw" --out "$out" $quick --machine "$machine" \
    --revision "$revision" --command "bash bench/stopping.sh${args[*]:+ ${args[*]}}" "${keep[@]}" || status=$?
rm -f "$raw/keep.csv.tmp"
exit $status
