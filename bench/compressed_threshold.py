#!/usr/bin/env python3
"""bench/compressed_threshold.py -- issue 24, part 3: the sticking threshold
of compressed aggregates against CPE aggregates, in filling factor and in
coordination number (docs/compressed_threshold.md).

    python3 bench/compressed_threshold.py --out DIR \
        LABEL:RUNS:REPORT[:GROUP] [LABEL:RUNS:REPORT[:GROUP] ...]

Each argument is one threshold search: a label, its run folder (the slots'
result.json files), its `dustdemd campaign report` folder (threshold.csv,
search_p<g>.dat) and the group (default 0) of a campaign with several.
Writes DIR/compressed_threshold.csv (one row per finished
run: label, the searched key's value, the measured phi(R_c) and coordination
number C of the target and projectile, outcome), prints per search the
threshold x_c with its 95 % interval (threshold.csv) and, where the key is
the filling factor, the coordination number there from a least-squares line
C(phi) through that search's runs; and draws DIR/compressed_threshold.png
(gnuplot): P(stick) against phi and against C, the runs as points,
each search's posterior mean and 95 % band.
"""
import csv
import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile


def runs_of(folder, group):
    rows = []
    for p in sorted(glob.glob(os.path.join(folder, "*-p%d-r*" % group, "result.json"))):
        with open(p) as f:
            r = json.load(f)
        a = r["aggregates"]
        rows.append({
            "job": os.path.basename(os.path.dirname(p)),
            "phi": 0.5 * (a[0]["filling_factor"] + a[1]["filling_factor"]),
            "c": 0.5 * (a[0]["coordination"] + a[1]["coordination"]),
            "method": a[0]["method"],
            "n": a[0]["n"] + a[1]["n"],
            "outcome": r["outcome"],
            "stick": 1 if r["outcome"] == "sticking" else 0,
            "scene": r["scene"],
        })
    return rows


def line_fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else 0.0
    return my - b * mx, b


def main(argv):
    if len(argv) < 3 or argv[0] != "--out":
        print(__doc__, file=sys.stderr)
        return 2
    out = argv[1]
    os.makedirs(out, exist_ok=True)
    searches = []
    for spec in argv[2:]:
        parts = spec.split(":")
        label, runs, report = parts[:3]
        if not label or any(ch.isspace() for ch in label):
            print("compressed_threshold: a label without blanks, got '%s'" % label, file=sys.stderr)
            return 2
        group = int(parts[3]) if len(parts) > 3 else 0
        with open(os.path.join(report, "threshold.csv")) as f:
            th = [r for r in csv.DictReader(f) if r["group"] == "p%d" % group][0]
        with open(os.path.join(runs, "campaign.json")) as f:
            camp = json.load(f)
        searches.append({"label": label, "runs": runs_of(runs, group), "th": th, "report": report,
                         "group": group, "key": camp["search"]["key"]})
    for s in searches:
        for r in s["runs"]:
            x = r["scene"]["setup"]["aggregate"]
            for part in s["key"].split(".")[2:]:
                x = x[part]
            r["x"] = x
    work = tempfile.mkdtemp(prefix="compressed_threshold.")
    pts = os.path.join(work, "runs.dat")
    with open(pts, "w") as f:
        f.write("# search phi (the key's value for a search in phi, else the measured phi(R_c)) C stick\n")
        for s in searches:
            phi_key = s["key"].endswith("filling_factor")
            for r in s["runs"]:
                f.write("%s %.6f %.4f %d\n" % (s["label"], r["x"] if phi_key else r["phi"], r["c"], r["stick"]))
    with open(os.path.join(out, "compressed_threshold.csv"), "w") as f:
        f.write("search,job,key,x,method,n,phi_rc,coordination,outcome\n")
        for s in searches:
            for r in s["runs"]:
                f.write("%s,%s,%s,%.10g,%s,%d,%.6f,%.4f,%s\n" % (s["label"], r["job"], s["key"], r["x"], r["method"],
                                                              r["n"], r["phi"], r["c"], r["outcome"]))
    print("| search | key | runs | stick | x_c | 95 % interval | sigma | stopped by precision | C at x_c | phi(R_c) at x_c |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for s in searches:
        th, rs = s["th"], s["runs"]
        xc = float(th["x_c"])
        c_at = phi_at = "-"
        if s["key"].endswith("filling_factor"):
            a, b = line_fit([r["x"] for r in rs], [r["c"] for r in rs])
            c_at = "%.2f" % (a + b * xc)
            a, b = line_fit([r["x"] for r in rs], [r["phi"] for r in rs])
            phi_at = "%.3f" % (a + b * xc)
        elif s["key"].endswith("coordination_number"):
            c_at = "%.2f" % xc
            phi_at = "%.3f" % (sum(r["phi"] for r in rs) / len(rs))
        print("| %s | `%s` | %d | %d | %.3f | [%.3f, %.3f] | %.3f | %s | %s | %s |" % (
            s["label"], s["key"], len(rs), sum(r["stick"] for r in rs), xc, float(th["ci95_lo"]),
            float(th["ci95_hi"]), float(th["sigma"]), "yes" if th["precision_reached"] == "1" else "no",
            c_at, phi_at))
    # the figure
    gp = os.path.join(work, "figure.gp")
    with open(gp, "w") as f:
        f.write("set terminal pngcairo size 1200,480 font ',11'\nset output '%s'\n" %
                os.path.join(out, "compressed_threshold.png"))
        f.write("set multiplot layout 1,2\nset yrange [-0.1:1.15]\nset key right center\n")
        f.write("set ylabel 'P(stick), runs at 1 (stick) and 0'\n")
        colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
        for panel, col, xl in (("phi", 2, "filling factor (searched: target phi(R_c) of compressed, N/R^3 of CPE)"),
                               ("c", 3, "coordination number C (measured)")):
            f.write("set xlabel '%s'\n" % xl)
            f.write("set xrange [0.28:0.72]\n" if panel == "phi" else "set xrange [*:*]\n")
            plots = []
            for i, s in enumerate(searches):
                c = colours[i % len(colours)]
                sel = "(strcol(1) eq '%s' ? $%d : 1/0)" % (s["label"], col)
                stick = "$4 + 0.03 * %d" % i
                plots.append("'%s' using %s:(%s) with points pt 7 ps 0.8 lc rgb '%s' title '%s runs'" % (
                    pts, sel, stick, c, s["label"]))
                key_is = "phi" if s["key"].endswith("filling_factor") else "c"
                if key_is == panel:
                    dat = os.path.join(s["report"], "search_p%d.dat" % s["group"])
                    plots.append("'%s' using 1:3:4 with filledcurves fs transparent solid 0.15 lc rgb '%s' notitle" %
                                 (dat, c))
                    plots.append("'%s' using 1:2 with lines lw 2 lc rgb '%s' title '%s posterior'" % (dat, c,
                                                                                                     s["label"]))
            f.write("plot " + ", \\\n     ".join(plots) + "\n")
        f.write("unset multiplot\n")
    try:
        subprocess.run(["gnuplot", gp], check=True)
    except (OSError, subprocess.CalledProcessError) as e:
        print("compressed_threshold: no figure (%s)" % e, file=sys.stderr)
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
