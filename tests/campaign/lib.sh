# lib.sh -- helpers for the campaign tests (sourced, POSIX sh), on top of
# tests/daemon/lib.sh (daemons, client, json, fail, note, $TMP).
#
# Every script is called as `sh SCRIPT DUSTDEMD DUSTDEM SOURCE_DIR`.  After
# sourcing, besides tests/daemon/lib.sh:
#   $HERE                          this folder (tiny.json, check_report.py)
#   expect_refused WHAT FRAGMENT CMD...   CMD exits 2 with FRAGMENT in its
#                                  stderr
#   run_expanded DIR [ID...]       dustdemd run --resume-or-start of each run
#                                  of an expanded campaign (all: runs.txt)
#   same_runs_csv A B              two runs.csv equal but for the
#                                  wall_seconds column
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/../daemon/lib.sh"

expect_refused() {
    what=$1
    fragment=$2
    shift 2
    rc=0
    "$@" >"$TMP/refused.out" 2>"$TMP/refused.err" || rc=$?
    [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2 ($(cat "$TMP/refused.err"))"
    grep -qF -- "$fragment" "$TMP/refused.err" || fail "$what: the message does not say '$fragment': $(cat "$TMP/refused.err")"
}

run_expanded() {
    dir=$1
    shift
    ids=${*:-$(cat "$dir/runs.txt")}
    for id in $ids; do
        "$DUSTDEMD" run "$dir/$id/scene.json" --out "$dir/$id" --resume-or-start --quiet >/dev/null 2>"$TMP/run.err" ||
            fail "dustdemd run of $id: $(cat "$TMP/run.err")"
    done
}

same_runs_csv() {
    python3 - "$1" "$2" <<'PY' || fail "$1 and $2 differ"
import csv, sys
a, b = (list(csv.reader(open(p))) for p in sys.argv[1:3])
w = a[0].index("wall_seconds")
strip = lambda rows: [r[:w] + r[w + 1:] for r in rows]
if a[0] != b[0] or strip(a) != strip(b):
    for x, y in zip(strip(a), strip(b)):
        if x != y:
            print("first difference:\n  %s\n  %s" % (x, y), file=sys.stderr)
            break
    sys.exit(1)
# the wall times are there, and positive, in both
for rows in (a, b):
    for r in rows[1:]:
        if r[rows[0].index("state")] == "done" and not float(r[w]) > 0:
            sys.exit("no wall time in a done row")
PY
}
