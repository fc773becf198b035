#!/usr/bin/env python3
"""check_search.py CAMPAIGN.json RUNS_DIR REPORT_DIR

Recomputes the numbers of a threshold-search report (threshold.csv, and
pooled.csv when the campaign asks for the pooled fit) from the result.json
files under RUNS_DIR, independently of libdustsearch: the model of
docs/search.md written out here with direct summation over the grid (no
precomputed table), its own quantiles and its own pooled fit.  Also checks
runs.csv's x, state and success columns against the folders.  Exits 1
naming the first number that differs.
"""
import csv
import json
import math
import os
import sys

camp = json.load(open(sys.argv[1]))
runs_dir, rep = sys.argv[2], sys.argv[3]
S = camp["search"]
lo, hi = S["range"]
target = S.get("target", 0.5)
budget = S["budget"]
success = set(S.get("success", ["sticking"]))
NX, NS, LAPSE = 201, 24, 0.02
lapse = min(LAPSE, target, 1 - target)
rng = hi - lo
h = rng / NX
xc = [lo + (i + 0.5) * h for i in range(NX)]
smin, smax = rng / 100, rng / 2
sig = [smin * (smax / smin) ** (j / (NS - 1)) for j in range(NS)]


def phi(u):
    return 0.5 * math.erfc(-u / math.sqrt(2))


def phi_inv(p):
    a, b = -40.0, 40.0
    for _ in range(200):
        m = 0.5 * (a + b)
        if phi(m) < p:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


zt = phi_inv((target - lapse / 2) / (1 - lapse))


def posterior(obs):
    """obs: [(x, y)]; returns weights w[s][j][i] (normalised)"""
    lw = [[[math.log(0.5)] * NX for _ in range(NS)] for _ in range(2)]
    for s in range(2):
        sg = 1.0 if s == 0 else -1.0
        for j in range(NS):
            row = lw[s][j]
            for i in range(NX):
                t = 0.0
                for x, y in obs:
                    p = lapse / 2 + (1 - lapse) * phi(zt + sg * (xc[i] - x) / sig[j])
                    p = min(max(p, 1e-300), 1 - 1e-16)
                    t += math.log(p) if y else math.log1p(-p)
                row[i] += t
    mx = max(v for a in lw for r in a for v in r)
    w = [[[math.exp(v - mx) for v in r] for r in a] for a in lw]
    tot = sum(v for a in w for r in a for v in r)
    return [[[v / tot for v in r] for r in a] for a in w]


def quantile(m, q, x0, dx):
    cum = 0.0
    for i, v in enumerate(m):
        if v > 0 and cum + v >= q:
            return x0 + dx * (i + min(max((q - cum) / v, 0), 1))
        cum += v
    return x0 + dx * len(m)


def close(name, got, want, tol):
    if not abs(float(got) - want) <= tol:
        sys.exit("%s: report %s, recomputed %.17g" % (name, got, want))


# the slots from the folders
npts = 1
keys = [k for k in camp.get("vary", {})]
for k in keys:
    npts *= len(camp["vary"][k])
groups = {}
rows = {r["job"]: r for r in csv.DictReader(open(os.path.join(rep, "runs.csv")))}
for p in range(npts):
    obs, nvoid = [], 0
    for k in range(1, budget + 1):
        rid = "%s-p%d-r%d" % (camp["name"], p, k)  # fewer than 10 points here
        d = os.path.join(runs_dir, rid)
        row = rows[rid]
        res = os.path.join(d, "result.json")
        if os.path.exists(res):
            r = json.load(open(res))
            x = r["scene"]
            for part in S["key"].split("."):
                x = x[part]
            y = 1 if r["outcome"] in success else 0
            obs.append((x, y))
            if float(row[S["key"]]) != x or row["success"] != str(y) or row["state"] != "done":
                sys.exit("runs.csv row %s: %s" % (rid, row))
        elif os.path.exists(os.path.join(d, "void")):
            nvoid += 1
            if row["state"] != "cancelled":
                sys.exit("runs.csv row %s: a void slot is %s" % (rid, row["state"]))
        elif not os.path.exists(os.path.join(d, "scene.json")):
            if row["state"] != "unchosen":
                sys.exit("runs.csv row %s: an unchosen slot is %s" % (rid, row["state"]))
    groups[p] = (obs, nvoid)

got = {r["group"]: r for r in csv.DictReader(open(os.path.join(rep, "threshold.csv")))}
marg = {}
for p, (obs, nvoid) in groups.items():
    w = posterior(obs)
    m = [sum(w[s][j][i] for s in range(2) for j in range(NS)) for i in range(NX)]
    marg[p] = m
    mean = sum(mi * x for mi, x in zip(m, xc))
    sd = math.sqrt(sum(mi * (x - mean) ** 2 for mi, x in zip(m, xc)) + h * h / 12)
    g = got["p%d" % p]
    T = 1e-6 * rng  # the library evaluates on-grid points from a table: 1e-9 of the range apart
    close("p%d x_c" % p, g["x_c"], mean, T)
    close("p%d sd" % p, g["sd"], sd, T)
    for name, q in (("median", 0.5), ("ci68_lo", 0.15865525393145705), ("ci68_hi", 0.8413447460685429),
                    ("ci95_lo", 0.025), ("ci95_hi", 0.975)):
        close("p%d %s" % (p, name), g[name], quantile(m, q, lo, h), 1e-5 * rng)
    close("p%d sigma" % p, g["sigma"], sum(w[s][j][i] * sig[j] for s in range(2) for j in range(NS)
                                           for i in range(NX)), 1e-6 * rng)
    close("p%d p_falling" % p, g["p_falling"], sum(w[0][j][i] for j in range(NS) for i in range(NX)), 1e-6)
    if int(g["outcomes"]) != len(obs) or int(g["void"]) != nvoid or int(g["successes"]) != sum(y for _, y in obs):
        sys.exit("p%d counts: %s" % (p, g))
    if g["precision_reached"] != ("1" if sd <= S["precision"] else "0"):
        sys.exit("p%d precision_reached: %s, sd %.17g" % (p, g["precision_reached"], sd))

with_obs = [p for p in range(npts) if groups[p][0]]
if S.get("pooled") and len(with_obs) < 2:
    if os.path.exists(os.path.join(rep, "pooled.csv")):
        sys.exit("pooled.csv written with fewer than two groups with outcomes")
elif S.get("pooled"):
    # lines a + b ln(g/g_ref) through the x_c densities (cell masses / h) of the groups with outcomes,
    # on a 201 x 201 grid
    gv = [camp["vary"][keys[0]][p] for p in with_obs]
    marg = [marg[p] for p in with_obs]
    npts = len(with_obs)
    lg = [math.log(v) for v in gv]
    lref = sum(lg) / len(lg)
    bmax = rng / (max(lg) - min(lg))
    NB = 201
    db = 2 * bmax / NB
    post = []
    for ia in range(NX):
        a = lo + (ia + 0.5) * h
        for ib in range(NB):
            b = -bmax + (ib + 0.5) * db
            s = 0.0
            for p in range(npts):
                f = (a + b * (lg[p] - lref) - lo) / h
                if not (0 <= f < NX):
                    s = None
                    break
                s += math.log(max(marg[p][int(f)], 1e-300))
            post.append((a, b, s))
    mx = max(s for _, _, s in post if s is not None)
    ws = [(a, b, math.exp(s - mx) if s is not None else 0.0) for a, b, s in post]
    tot = sum(v for _, _, v in ws)
    mb = [0.0] * NB
    for k, (a, b, v) in enumerate(ws):
        mb[k % NB] += v / tot
    bmean = sum(m * (-bmax + (i + 0.5) * db) for i, m in enumerate(mb))
    amean = sum(a * v for a, _, v in ws) / tot
    pc = list(csv.DictReader(open(os.path.join(rep, "pooled.csv"))))[0]
    close("pooled g_ref", pc["g_ref"], math.exp(lref), 1e-9)
    close("pooled a", pc["a"], amean, 1e-6 * rng)
    close("pooled b", pc["b"], bmean, 1e-6 * bmax)
    close("pooled b_ci95_lo", pc["b_ci95_lo"], quantile(mb, 0.025, -bmax, db), 1e-5 * bmax)
    close("pooled b_ci95_hi", pc["b_ci95_hi"], quantile(mb, 0.975, -bmax, db), 1e-5 * bmax)
print("check_search: %d groups recomputed" % len(groups))
