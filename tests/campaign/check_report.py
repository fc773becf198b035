"""check_report.py -- checks a campaign report against the runs' result.json
files, recomputing every number independently of libdustreport.

    python3 check_report.py REPORT_DIR RUNS_DIR
        RUNS_DIR/<run-id>/result.json are the results (an expanded campaign);
    python3 check_report.py REPORT_DIR --results ID=PATH ...
        the results named one by one (the daemon path).

Checks (tolerances: 1e-12 absolute on f_gro statistics, which are sums of at
most a few hundred terms of magnitude <= 1 computed in another order):
  runs.csv     one row per run; every finished run's n_total, n_target,
               n_largest, outcome, steps, time equal its result.json, and
               f_gro = (N_lar - N_tar)/N_pro recomputed from the integers;
  summary.csv  per point the N_lar of each run and the mean f_gro; per group
               the mean, the standard error s/sqrt(n) (s with denominator
               n - 1), the sticking count and fraction and the 95 % Wilson
               interval, with z from statistics.NormalDist;
  report.md    names every group with its f_gro,mean +- SE as printed (%.3f);
  PNGs         both figures are PNG files: signature, IHDR of 1100 x 720,
               every chunk's CRC, an IDAT stream that inflates to exactly
               height x (1 + width x bytes per pixel) bytes, and 10 kB - 5 MB.
Exit status 0, or 1 with the first problem on stderr.
"""
import csv
import json
import math
import os
import statistics
import struct
import sys
import zlib

TOL = 1e-12


def fail(msg):
    print("check_report: " + msg, file=sys.stderr)
    sys.exit(1)


def close(a, b, what):
    if a == "" and b is None:
        return
    if a == "" or b is None or abs(float(a) - b) > TOL:
        fail("%s: report has %r, recomputed %r" % (what, a, b))


def check_png(path):
    data = open(path, "rb").read()
    if not 10_000 <= len(data) <= 5_000_000:
        fail("%s: %d bytes, not a plausible figure" % (path, len(data)))
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("%s: no PNG signature" % path)
    pos, idat, ihdr, kind = 8, b"", None, b""
    while pos + 8 <= len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        if pos + 12 + n > len(data):
            fail("%s: truncated in a chunk" % path)
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        if zlib.crc32(kind + body) != crc:
            fail("%s: bad CRC in chunk %r" % (path, kind))
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
        if kind == b"IEND":
            break
    if ihdr is None or kind != b"IEND":
        fail("%s: no IHDR or IEND" % path)
    width, height, depth, colour = ihdr[:4]
    if (width, height) != (1100, 720):
        fail("%s: %d x %d pixels, expected 1100 x 720" % (path, width, height))
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[colour]
    row = 1 + (width * channels * depth + 7) // 8
    raw = zlib.decompress(idat)
    if len(raw) != height * row:
        fail("%s: image data of %d bytes, expected %d" % (path, len(raw), height * row))


def main():
    rep = sys.argv[1]
    results = {}
    if sys.argv[2] == "--results":
        for a in sys.argv[3:]:
            rid, path = a.split("=", 1)
            results[rid] = json.load(open(path))
    else:
        for rid in os.listdir(sys.argv[2]):
            p = os.path.join(sys.argv[2], rid, "result.json")
            if os.path.isfile(p):
                results[rid] = json.load(open(p))

    rows = list(csv.DictReader(open(os.path.join(rep, "runs.csv"))))
    if not rows:
        fail("runs.csv has no rows")
    keys = [k for k in rows[0] if k.startswith("setup.") or k in ("time_step", "material") or k.startswith("effects.")]
    seen = set()
    for r in rows:
        rid = r["job"]
        seen.add(rid)
        res = results.get(rid)
        if res is None:
            if r["state"] == "done" or r["n_largest"] != "":
                fail("runs.csv: %s is done but there is no result for it" % rid)
            continue
        if r["state"] != "done":
            fail("runs.csv: %s has a result but state %s" % (rid, r["state"]))
        for k in ("n_total", "n_target", "n_largest", "steps"):
            if int(r[k]) != res[k]:
                fail("runs.csv: %s %s = %s, result.json %s" % (rid, k, r[k], res[k]))
        if r["outcome"] != res["outcome"]:
            fail("runs.csv: %s outcome %s, result.json %s" % (rid, r["outcome"], res["outcome"]))
        if float(r["time"]) != res["time"]:
            fail("runs.csv: %s time %s, result.json %r" % (rid, r["time"], res["time"]))
        f = (res["n_largest"] - res["n_target"]) / res["n_projectile"]
        close(r["f_gro"], f, "runs.csv %s f_gro" % rid)
        if int(r["seed"]) != res["scene"]["setup"]["seed"]:
            fail("runs.csv: %s seed %s, its scene %s" % (rid, r["seed"], res["scene"]["setup"]["seed"]))
    missing = set(results) - seen
    if missing:
        fail("runs.csv lacks %s" % sorted(missing))

    # recompute per point and per group (the group is the first varied key)
    gkey = keys[0]
    point = {}
    for r in rows:
        point.setdefault(r["point"], []).append(r)
    z = statistics.NormalDist().inv_cdf(0.975)
    summary = list(csv.DictReader(open(os.path.join(rep, "summary.csv"))))
    md = open(os.path.join(rep, "report.md")).read()
    groups_checked = 0
    for s in summary:
        if s["level"] == "point":
            members = [r for r in rows if all(r[k] == s[k] for k in keys)]
        else:
            members = [r for r in rows if r[gkey] == s[gkey]]
        done = [r for r in members if r["state"] == "done"]
        fg = [(results[r["job"]]["n_largest"] - results[r["job"]]["n_target"]) / results[r["job"]]["n_projectile"]
              for r in done]
        if int(s["n_runs"]) != len(members) or int(s["n_finished"]) != len(done):
            fail("summary.csv: %s row %s: %s/%s runs, recomputed %d/%d" % (s["level"], s[gkey], s["n_finished"],
                                                                           s["n_runs"], len(done), len(members)))
        mean = statistics.fmean(fg) if fg else None
        se = statistics.stdev(fg) / math.sqrt(len(fg)) if len(fg) >= 2 else None
        close(s["f_gro_mean"], mean, "summary.csv %s %s mean" % (s["level"], s[gkey]))
        close(s["f_gro_se"], se, "summary.csv %s %s SE" % (s["level"], s[gkey]))
        k = sum(1 for r in done if results[r["job"]]["outcome"] == "sticking")
        if int(s["sticking"]) != k:
            fail("summary.csv: sticking %s, recomputed %d" % (s["sticking"], k))
        if done:
            n = len(done)
            p = k / n
            c = (p + z * z / (2 * n)) / (1 + z * z / n)
            h = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
            close(s["sticking_fraction"], p, "summary.csv fraction")
            close(s["wilson_low"], max(0.0, c - h), "summary.csv Wilson low")
            close(s["wilson_high"], min(1.0, c + h), "summary.csv Wilson high")
        if s["level"] == "point":
            runs = sorted(members, key=lambda r: int(r["run"]))
            for i, r in enumerate(runs):
                want = str(results[r["job"]]["n_largest"]) if r["state"] == "done" else ""
                if s["n_largest_run%d" % (i + 1)] != want:
                    fail("summary.csv: point %s run %d N_lar %s, result %s" % (s[gkey], i + 1,
                                                                            s["n_largest_run%d" % (i + 1)], want))
        else:
            groups_checked += 1
            if mean is not None and se is not None:
                text = "%.3f ± %.3f" % (mean, se)
                if ("| %s | %d of %d | %s |" % (s[gkey], len(done), len(members), text)) not in md:
                    fail("report.md lacks the row of %s = %s with %s" % (gkey, s[gkey], text))
    if groups_checked == 0:
        fail("summary.csv has no group rows")
    for png in ("f_gro_vs_v.png", "f_gro_mean_vs_R.png"):
        check_png(os.path.join(rep, png))
    print("check_report: %d runs, %d finished, %d groups: every number recomputed" % (len(rows), len(results),
                                                                                     groups_checked))


main()
