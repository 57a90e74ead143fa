#!/usr/bin/env python3
"""The table of the hybrid estimators in docs/extending.md: for each run folder, AVE's mean error and the
improvement of BAC, the hybrids and the oracle over AVE (from summary.json: BCa 95 % CI, Holm
verdict), and each hybrid against the better of AVE and BAC at the same horizon (paired
Wilcoxon signed-rank, normal approximation with tie correction, Holm over the 9 test horizons;
computed here from tracks.csv).
Usage: hybrid_table.py RUN_DIR [RUN_DIR ...]"""
import csv
import json
import math
import os
import sys

HORIZONS = [0.5, 1.0, 2.0, 5.0]
HYBRIDS = ["mse_weighted", "pruned_ave"]


def wilcoxon_p(d):
    d = [x for x in d if x != 0.0]
    n = len(d)
    if n == 0:
        return 1.0, 0.0
    order = sorted(range(n), key=lambda i: abs(d[i]))
    ranks = [0.0] * n
    i = 0
    tie = 0.0
    while i < n:
        j = i
        while j + 1 < n and abs(d[order[j + 1]]) == abs(d[order[i]]):
            j += 1
        r = 0.5 * (i + j) + 1.0
        for k in range(i, j + 1):
            ranks[order[k]] = r
        t = j - i + 1
        tie += t ** 3 - t
        i = j + 1
    w_plus = sum(r for r, x in zip(ranks, d) if x > 0)
    mean = n * (n + 1) / 4.0
    var = n * (n + 1) * (2 * n + 1) / 24.0 - tie / 48.0
    z = (w_plus - mean - math.copysign(0.5, w_plus - mean)) / math.sqrt(var) if var > 0 else 0.0
    return math.erfc(abs(z) / math.sqrt(2.0)), w_plus - mean


def holm(p):
    idx = sorted(range(len(p)), key=lambda i: p[i])
    out = [0.0] * len(p)
    run = 0.0
    for rank, i in enumerate(idx):
        run = max(run, min(1.0, (len(p) - rank) * p[i]))
        out[i] = run
    return out


def load_tracks(run):
    by = {}
    with open(os.path.join(run, "tracks.csv")) as f:
        for row in csv.DictReader(f):
            by.setdefault(row["method"], {}).setdefault(float(row["horizon_s"]), {})[int(row["track"])] = float(
                row["angle_rad"])
    return by


def nearest(hs, h):
    return min(hs, key=lambda x: abs(x - h))


def main(runs):
    print("| scenario | method | 0.5 s | 1 s | 2 s | 5 s | verdict vs AVE | vs better of AVE and BAC |")
    print("|---|---|---|---|---|---|---|---|")
    for run in runs:
        with open(os.path.join(run, "summary.json")) as f:
            s = json.load(f)
        name = s["metadata"].get("scenario", os.path.basename(run))
        methods = {m["method"]: m for m in s["methods"]}
        tracks = load_tracks(run)
        test_h = s["test_horizons_s"]
        ave = methods["ave"]
        cells = []
        for h in HORIZONS:
            hh = next(x for x in ave["horizons"] if abs(x["horizon_s"] - nearest([y["horizon_s"] for y in ave["horizons"]], h)) < 1e-12)
            cells.append("%.3f mrad" % (1e3 * hh["mean_rad"]))
        print("| `%s` (%d tracks) | AVE (mean error) | %s | | |" % (name, s["tracks"]["included"] if isinstance(s.get("tracks"), dict) else 0, " | ".join(cells)))
        for m in ["bac"] + HYBRIDS + ["oracle"]:
            if m not in methods:
                continue
            ms = methods[m]
            cells = []
            verdicts = {}
            for h in HORIZONS:
                hz = [x["horizon_s"] for x in ms["horizons"]]
                hh = ms["horizons"][hz.index(nearest(hz, h))]
                ci = hh["improvement_ci"]
                cells.append("%+.1f [%+.1f, %+.1f]" % (hh["improvement_pct"], ci["lo"], ci["hi"]))
            for hh in ms["horizons"]:
                if hh.get("tested"):
                    verdicts.setdefault(hh["verdict"], []).append("%g" % hh["horizon_s"])
            v = "; ".join("%s at %s s" % (k, ", ".join(x)) for k, x in verdicts.items())
            vs = ""
            if m in HYBRIDS:
                # Against the better of AVE and BAC at each test horizon (by mean error).
                ps, signs, worse_than = [], [], []
                for h in test_h:
                    hk = nearest(list(tracks[m].keys()), h)
                    e = tracks[m][hk]
                    a, b = tracks["ave"][hk], tracks["bac"][hk]
                    best = a if sum(a.values()) <= sum(b.values()) else b
                    worse_than.append("AVE" if best is a else "BAC")
                    d = [e[t] - best[t] for t in e]
                    p, sgn = wilcoxon_p(d)
                    ps.append(p)
                    signs.append(sgn)
                adj = holm(ps)
                worse = ["%g (%s)" % (h, wt) for h, q, sg, wt in zip(test_h, adj, signs, worse_than) if q < 0.05 and sg > 0]
                better = ["%g" % h for h, q, sg in zip(test_h, adj, signs) if q < 0.05 and sg < 0]
                vs = ("significantly worse at %s s" % ", ".join(worse)) if worse else "never significantly worse"
                vs += ("; significantly better at %s s" % ", ".join(better)) if better else "; never significantly better"
            print("| | %s | %s | %s | %s |" % (m, " | ".join(cells), v, vs))


if __name__ == "__main__":
    main(sys.argv[1:])
