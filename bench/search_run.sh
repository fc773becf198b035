#!/usr/bin/env bash
# bench/search_run.sh -- drive a threshold-search campaign without a
# server: rounds of `dustdemd campaign next`, running every chosen slot that
# has no result yet (N at a time, one thread each, nice 10), until the
# search says "search done"; then `dustdemd campaign report`.
#
#   bash bench/search_run.sh CAMPAIGN RUNS [--jobs N] [--build DIR] [--report DIR]
#
# RUNS is the campaign's run folder (created, or resumed: slots with a
# result.json are not run again, a killed round resumes from its
# checkpoints).  The report goes to RUNS-report unless --report says.
# Docs: docs/search.md "Running a search".
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[ $# -ge 2 ] || { echo "usage: bash bench/search_run.sh CAMPAIGN RUNS [--jobs N] [--build DIR] [--report DIR]" >&2; exit 2; }
campaign=$1 runs=$2
shift 2
jobs=1 build=$root/build report=""
while [ $# -gt 0 ]; do
    case "$1" in
    --jobs) jobs=$2; shift ;;
    --build) build=$2; shift ;;
    --report) report=$2; shift ;;
    *) echo "search_run: unknown option $1" >&2; exit 2 ;;
    esac
    shift
done
[ -n "$report" ] || report=$runs-report
dd=$build/daemon/dustdemd
[ -x "$dd" ] || { echo "search_run: $dd not found: build first" >&2; exit 2; }
mkdir -p "$runs"
round=0
while :; do
    round=$((round + 1))
    "$dd" campaign next "$campaign" --runs "$runs" > "$runs/next.log" 2>&1 || { cat "$runs/next.log" >&2; exit 1; }
    grep '^group' "$runs/next.log" | sed "s/^/round $round: /"
    grep -q "search done" "$runs/next.log" && break
    todo=$(for d in "$runs"/*/; do
        [ -f "$d/scene.json" ] && [ ! -f "$d/result.json" ] && [ ! -e "$d/void" ] && basename "$d"
    done || true)
    [ -n "$todo" ] || { echo "search_run: nothing to run and the search is not done (see $runs/next.log)" >&2; exit 1; }
    echo "$todo" | xargs -P "$jobs" -I{} sh -c \
        "nice -n 10 '$dd' run '$runs/{}/scene.json' --out '$runs/{}' --resume-or-start --threads 1 --quiet > '$runs/{}.log' 2>&1 || touch '$runs/{}/void'"
done
"$dd" campaign report "$runs" --out "$report"
