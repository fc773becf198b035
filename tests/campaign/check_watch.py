"""check_watch.py -- the diagnostics columns of a campaign report
(max_compression_length, partition_step and the energy shares of runs.csv;
the per-group tables of report.md), recomputed from each run's
diagnostics.csv and result.json independently of libdustreport.

    python3 check_watch.py REPORT_DIR RUNS_DIR       (RUNS_DIR/<id>/...)
    python3 check_watch.py REPORT_DIR --dirs ID=DIR ...

The maximum compression length is the largest compression_length of the
rows up to the closest approach (the first row of smallest separation); the partition row is the last with step <= result.json's
decision.step (the last row when decision is null); each share is that
row's energy over the first row's e_kin.  The report prints every number
as the shortest text that reads back as the same double, so the check is
exact.  Exit status 0, or 1 with the first problem on stderr.
"""
import csv
import json
import os
import sys

COLS = ["max_compression_length", "partition_step", "kin_share", "normal_share", "sliding_share", "rolling_share",
        "twisting_share", "damping_share"]


def fail(msg):
    print("check_watch: " + msg, file=sys.stderr)
    sys.exit(1)


def expect(rid, res, diag_path):
    rows = list(csv.DictReader(open(diag_path)))
    dec = res["decision"]
    at = rows[-1]
    if dec is not None:
        at = [r for r in rows if int(r["step"]) <= dec["step"]][-1]
    e0 = float(rows[0]["e_kin"])
    # the closest approach: the first row of the smallest separation
    seps = [float(r["separation"]) for r in rows]
    ca = min(range(len(rows)), key=lambda i: (seps[i], i))
    want = {"max_compression_length": max([0.0] + [float(r["compression_length"]) for r in rows[:ca + 1]]),
            "partition_step": int(at["step"])}
    for k, c in (("kin_share", "e_kin"), ("normal_share", "e_normal"), ("sliding_share", "e_sliding"),
                 ("rolling_share", "e_rolling"), ("twisting_share", "e_twisting"), ("damping_share", "e_damping")):
        want[k] = float(at[c]) / e0
    return want


def main():
    rep = sys.argv[1]
    dirs = {}
    if len(sys.argv) > 2 and sys.argv[2] == "--dirs":
        for a in sys.argv[3:]:
            k, v = a.split("=", 1)
            dirs[k] = v
    else:
        for rid in os.listdir(sys.argv[2]):
            dirs[rid] = os.path.join(sys.argv[2], rid)
    rows = list(csv.DictReader(open(os.path.join(rep, "runs.csv"))))
    md = open(os.path.join(rep, "report.md")).read()
    checked = 0
    for r in rows:
        for c in COLS:
            if c not in r:
                fail("runs.csv has no column %s" % c)
        d = dirs.get(r["job"])
        resp = os.path.join(d, "result.json") if d else None
        diag = os.path.join(d, "diagnostics.csv") if d else None
        if resp is None or not os.path.isfile(resp) or not os.path.isfile(diag):
            if any(r[c] != "" for c in COLS):
                fail("runs.csv: %s has diagnostics columns but no finished run with diagnostics.csv" % r["job"])
            continue
        want = expect(r["job"], json.load(open(resp)), diag)
        for c in COLS:
            got = int(r[c]) if c == "partition_step" else float(r[c])
            if got != want[c]:
                fail("runs.csv: %s %s = %s, recomputed %r" % (r["job"], c, r[c], want[c]))
        # report.md: the run's row in its group's table (max compression in um, %.4g)
        if ("| %.4g | %.3f |" % (want["max_compression_length"] * 1e6, want["kin_share"])) not in md:
            fail("report.md has no row with %s's max compression %.4g um and kinetic share %.3f"
                 % (r["job"], want["max_compression_length"] * 1e6, want["kin_share"]))
        checked += 1
    if checked == 0:
        fail("no finished run with a diagnostics.csv to check")
    if "## Compression and energy partition" not in md:
        fail("report.md has no compression and energy partition table")
    print("check_watch: %d runs' diagnostics columns recomputed" % checked)


main()
