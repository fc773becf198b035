#!/usr/bin/env python3
"""bench/sensitivity_stats.py -- the table of docs/sensitivity.md (issue 19), stdlib only.

    sensitivity_stats.py --campaigns DIR --runs DIR --md FILE --csv FILE --plot-data FILE VARIANT...
    sensitivity_stats.py --self-test

Per variant (a campaign examples/campaigns/sensitivity/VARIANT.json, its runs expanded under
RUNS/VARIANT/<run-id>/ by bench/sensitivity.sh): the runs finished, the sticking fraction with
its 95 % Wilson score interval, Fisher's exact test (two-sided) of its 2x2 table against the
first variant (the default), the mean f_gro, the runs whose outcome differs from the default's
run of the same index (same seed: the same aggregate pair where the variant builds them the same
way), split by direction, with the exact McNemar test of those discordant pairs, and the CPU time (RUNS/VARIANT/<id>/cpu_seconds, written by the bench; the result's
wall_seconds where it is missing).  The table replaces the lines between
"<!-- BEGIN generated: sensitivity table" and "<!-- END generated" of the markdown file.
"""
import argparse
import json
import math
import os
import sys

Z95 = 1.959963984540054  # the 0.975 quantile of the standard normal


def wilson(k, n, z=Z95):
    """The Wilson score interval of k successes in n trials."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return (max(0.0, centre - half), min(1.0, centre + half))


def _log_choose(n, k):
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def fisher_two_sided(a, b, c, d):
    """Fisher's exact test of the 2x2 table [[a, b], [c, d]]: the sum of the hypergeometric
    probabilities of every table with the same margins that is no more probable than the one
    observed (relative tolerance 1e-7, as R's fisher.test)."""
    r1, c1, n = a + b, a + c, a + b + c + d
    if n == 0:
        return 1.0
    lo, hi = max(0, c1 - (n - r1)), min(r1, c1)
    logden = _log_choose(n, c1)

    def prob(x):
        return math.exp(_log_choose(r1, x) + _log_choose(n - r1, c1 - x) - logden)

    p_obs = prob(a)
    total = sum(prob(x) for x in range(lo, hi + 1) if prob(x) <= p_obs * (1 + 1e-7))
    return min(1.0, total)


def mcnemar_exact(b, c):
    """The exact (binomial) McNemar test of b and c discordant pairs, two-sided:
    2 P(X <= min(b, c)) for X ~ Binomial(b + c, 1/2), at most 1."""
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(b, c) + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def self_test():
    """Known values: Wilson intervals (closed forms, the textbook 5 of 10, and the defining
    score equation solved independently), Fisher p values (exact fractions and R's fisher.test
    on the same table), McNemar exact p values (binomial sums)."""
    failures = 0

    def close(name, got, want, tol):
        nonlocal failures
        ok = abs(got - want) <= tol
        print(("ok   " if ok else "FAIL ") + f"{name}: {got:.6g} (want {want:.6g})")
        failures += not ok

    # k = 0: the upper end is z^2 / (n + z^2) exactly; k = n: the lower end is n / (n + z^2)
    close("wilson(0, 10) hi", wilson(0, 10)[1], Z95 ** 2 / (10 + Z95 ** 2), 1e-15)
    close("wilson(0, 10) lo", wilson(0, 10)[0], 0.0, 0.0)
    close("wilson(24, 24) lo", wilson(24, 24)[0], 24 / (24 + Z95 ** 2), 1e-15)
    # 5 of 10: [0.2366, 0.7634]; 81 of 263 (Wallis 2013's example): [0.2553, 0.3662]
    close("wilson(5, 10) lo", wilson(5, 10)[0], 0.236593, 1e-6)
    close("wilson(5, 10) hi", wilson(5, 10)[1], 0.763407, 1e-6)
    # the defining property: the ends are the p0 at which the score statistic
    # |k/n - p0| / sqrt(p0 (1 - p0) / n) equals z (solved here by bisection)
    for k, n in ((81, 263), (7, 24), (12, 24)):
        def score(p0):
            return abs(k / n - p0) / math.sqrt(p0 * (1 - p0) / n) - Z95
        ends = []
        for a_, b_ in ((1e-12, k / n), (k / n, 1 - 1e-12)):
            for _ in range(200):
                m = 0.5 * (a_ + b_)
                if (score(a_) > 0) == (score(m) > 0):
                    a_ = m
                else:
                    b_ = m
            ends.append(0.5 * (a_ + b_))
        close(f"wilson({k}, {n}) lo (score)", wilson(k, n)[0], ends[0], 1e-12)
        close(f"wilson({k}, {n}) hi (score)", wilson(k, n)[1], ends[1], 1e-12)
    # Fisher's tea tasting: [[3, 1], [1, 3]] two-sided p = 0.4857 (= 34/70)
    close("fisher tea", fisher_two_sided(3, 1, 1, 3), 34 / 70, 1e-12)
    # [[1, 9], [11, 3]]: p = 0.002759 (R: fisher.test(matrix(c(1, 11, 9, 3), 2)))
    close("fisher [[1,9],[11,3]]", fisher_two_sided(1, 9, 11, 3), 0.0027594, 1e-6)
    # equal tables: p = 1; symmetric in rows and columns
    close("fisher equal", fisher_two_sided(12, 12, 12, 12), 1.0, 1e-12)
    close("fisher transposed", fisher_two_sided(1, 11, 9, 3), fisher_two_sided(1, 9, 11, 3), 1e-15)
    # [[0, 24], [24, 0]]: 2 / C(48, 24)
    close("fisher extreme", fisher_two_sided(0, 24, 24, 0), 2 / math.comb(48, 24), 1e-25)
    # McNemar exact: 1 and 9 discordant pairs: 2 * 11 / 1024; 3 and 6: 2 * 130 / 512
    close("mcnemar(1, 9)", mcnemar_exact(1, 9), 22 / 1024, 1e-15)
    close("mcnemar(3, 6)", mcnemar_exact(3, 6), 260 / 512, 1e-15)
    close("mcnemar(0, 0)", mcnemar_exact(0, 0), 1.0, 0.0)
    return 1 if failures else 0


def read_variant(campaigns, runs, name):
    with open(os.path.join(campaigns, name + ".json")) as fh:
        camp = json.load(fh)
    base = os.path.join(runs, name)
    ids = []
    if os.path.exists(os.path.join(base, "runs.txt")):
        with open(os.path.join(base, "runs.txt")) as fh:
            ids = [line.strip() for line in fh if line.strip()]
    rows = []
    for rid in ids:
        path = os.path.join(base, rid, "result.json")
        if not os.path.exists(path):
            rows.append(None)
            continue
        with open(path) as fh:
            res = json.load(fh)
        cpu_path = os.path.join(base, rid, "cpu_seconds")
        if os.path.exists(cpu_path):
            with open(cpu_path) as fh:
                cpu, cpu_measured = float(fh.read().strip()), True
        else:
            cpu, cpu_measured = float(res.get("wall_seconds", 0.0)), False
        rows.append({"outcome": res["outcome"], "f_gro": float(res["f_gro"]), "cpu": cpu,
                     "cpu_measured": cpu_measured, "seed": res["scene"]["setup"].get("seed")})
    return camp, ids, rows


def fmt_p(p):
    return "1" if p >= 0.9995 else (f"{p:.3f}" if p >= 0.001 else f"{p:.1e}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--self-test", action="store_true")
    ap.add_argument("--campaigns")
    ap.add_argument("--runs")
    ap.add_argument("--md")
    ap.add_argument("--csv")
    ap.add_argument("--plot-data")
    ap.add_argument("variants", nargs="*")
    a = ap.parse_args()
    if a.self_test:
        return self_test()
    if not (a.campaigns and a.runs and a.md and a.csv and a.plot_data and a.variants):
        ap.error("--campaigns, --runs, --md, --csv, --plot-data and at least one VARIANT are needed")

    table = []
    for name in a.variants:
        camp, ids, rows = read_variant(a.campaigns, a.runs, name)
        done = [r for r in rows if r is not None]
        n = len(done)
        k = sum(r["outcome"] == "sticking" for r in done)
        table.append({"name": name, "camp": camp, "planned": len(ids) or camp["vary"].get("runs", 1),
                      "rows": rows, "n": n, "k": k})
    ref = table[0]
    csv_lines = ["variant,runs_planned,runs_done,sticking,fraction,wilson_lo,wilson_hi,fisher_p,"
                 "changed_vs_default,f_gro_mean,cpu_s_total,cpu_s_per_run"]
    md = ["| variant | runs | sticking | fraction | 95 % Wilson | Fisher p vs default | "
          "outcomes changed (same seed; ↓ stick to not, ↑ not to stick) | mean f_gro | CPU s (per run) |",
          "|---|---|---|---|---|---|---|---|---|"]
    plot = []
    notes = []
    for i, t in enumerate(table):
        n, k = t["n"], t["k"]
        done = [r for r in t["rows"] if r is not None]
        lo, hi = wilson(k, n)
        frac = k / n if n else float("nan")
        if i == 0:
            p_txt, p_val = "—", ""
        else:
            p = fisher_two_sided(k, n - k, ref["k"], ref["n"] - ref["k"])
            p_txt, p_val = fmt_p(p), f"{p:.6g}"
        changed = lost = 0  # lost: the default's run stuck, this one did not
        paired = 0
        for r, q in zip(t["rows"], ref["rows"]):
            if r is not None and q is not None:
                paired += 1
                rs, qs = r["outcome"] == "sticking", q["outcome"] == "sticking"
                changed += rs != qs
                lost += qs and not rs
        ch_txt = ("—" if i == 0 else f"{changed} of {paired} ({lost} ↓, {changed - lost} ↑; "
                  f"McNemar p {fmt_p(mcnemar_exact(lost, changed - lost))})")
        fg = sum(r["f_gro"] for r in done) / n if n else float("nan")
        cpu = sum(r["cpu"] for r in done)
        if any(not r["cpu_measured"] for r in done):
            notes.append(f"{t['name']}: the CPU time of some runs is their wall time (no cpu_seconds)")
        runs_txt = f"{n}" if n == t["planned"] else f"{n} of {t['planned']}"
        desc = t["camp"].get("description", "")
        md.append(f"| [{t['name']}](../examples/campaigns/sensitivity/{t['name']}.json) | {runs_txt} | "
                  f"{k} | {frac:.2f} | [{lo:.2f}, {hi:.2f}] | {p_txt} | {ch_txt} | {fg:.3f} | "
                  f"{cpu:.0f} ({cpu / n if n else 0:.1f}) |")
        csv_lines.append(f"{t['name']},{t['planned']},{n},{k},{frac:.6g},{lo:.6g},{hi:.6g},{p_val},"
                         f"{'' if i == 0 else changed},{fg:.6g},{cpu:.2f},{cpu / n if n else 0:.3f}")
        plot.append(f"{i} \"{t['name']}\" {frac:.6g} {lo:.6g} {hi:.6g}")
        del desc
    for note in notes:
        md.append("")
        md.append(f"Note: {note}.")

    with open(a.csv, "w") as fh:
        fh.write("\n".join(csv_lines) + "\n")
    with open(a.plot_data, "w") as fh:
        fh.write("# index name fraction wilson_lo wilson_hi\n" + "\n".join(plot) + "\n")
    if os.path.exists(a.md):
        with open(a.md) as fh:
            text = fh.read().split("\n")
    else:
        text = ["# Sensitivity", "", "<!-- BEGIN generated: sensitivity table (bash bench/sensitivity.sh) -->",
                "<!-- END generated -->", ""]
    out, skip, found = [], False, False
    for line in text:
        if line.startswith("<!-- BEGIN generated: sensitivity table"):
            out.append(line)
            out.extend(md)
            skip, found = True, True
            continue
        if skip and line.startswith("<!-- END generated"):
            skip = False
        if not skip:
            out.append(line)
    if not found:
        print(f"sensitivity_stats.py: {a.md} has no 'BEGIN generated: sensitivity table' line", file=sys.stderr)
        return 1
    with open(a.md, "w") as fh:
        fh.write("\n".join(out))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
