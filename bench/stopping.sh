#!/usr/bin/env bash
# stopping.sh -- the stopping rule against full-length runs: docs/stopping.csv
# and docs/stopping.md (see bench/stopping.c for what each case measures).
#
#   bash bench/stopping.sh [--quick] [--jobs N] [--build DIR] [--out DIR] [--raw DIR] [--resume]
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
#
# The full set (22 collisions, each to t_touch + 10 T_R) takes about 2.4 CPU
# hours: 1.2 hours on 2 otherwise idle cores.  Processes run at nice 19.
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
args=()
while [ $# -gt 0 ]; do
    case "$1" in
    --quick) quick=--quick; args+=("$1") ;;
    --jobs) jobs=$2; args+=("$1" "$2"); shift ;;
    --build) build=$2; shift ;;
    --out) out=$2; shift ;;
    --raw) raw=$2; shift ;;
    --resume) resume=1 ;;
    *) echo "usage: bash bench/stopping.sh [--quick] [--jobs N] [--build DIR] [--out DIR] [--raw DIR] [--resume]" >&2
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
if [ "$resume" = 0 ]; then
    rm -f "$raw"/*.csv "$raw"/.*.tmp "$raw"/trace/*.csv "$raw"/trace/.*.tmp
fi
revision=$(bench_revision "$root" "$raw" "$resume" stopping)

export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
todo=$("$bin" list $quick | while read -r r p v s; do [ -e "$raw/${r}_${p}_${v}_${s}.csv" ] || echo "$r $p $v $s"; done)
n=$(printf '%s\n' "$todo" | grep -c . || true)
echo "stopping: $n cases in $jobs processes, rows in $raw ($(date -u +%H:%M:%S) UTC)" >&2
start=$(date +%s)
status=0
if [ "$n" -gt 0 ]; then
    printf '%s\n' "$todo" | xargs -P "$jobs" -L 1 nice -n 19 "$bin" task --raw "$raw" || status=$?
fi
echo "stopping: cases done in $(( $(date +%s) - start )) s (status $status)" >&2

machine=$(bench_machine)
"$bin" table --raw "$raw" --out "$out" $quick --machine "$machine" \
    --revision "$revision" --command "bash bench/stopping.sh${args[*]:+ ${args[*]}}"
exit $status
