#!/usr/bin/env python3
"""CTest check of the statistics library against SciPy (Debian's python3-scipy):

    check_stats_scipy.py STATS_VALUES_EXE

Fixed-seed cases go through tests/results/stats_values (the library's WilcoxonSignedRank,
HolmAdjust and BCa BootstrapCi) and are compared with:

  Wilcoxon  scipy.stats.wilcoxon (zero_method 'wilcox'). Without ties or zeros and n <= 50 both
            use the exact null distribution: p-values to 1e-9 relative. Otherwise the library uses
            the normal approximation with tie correction and continuity correction, compared with
            method='approx', correction=True to 1e-7 relative (two-sided, and the one-sided tail
            the statistic lies in). With ties and n <= 50 and no zeros SciPy's default takes the
            untied exact distribution; the library does not (its p-value is printed beside).
  Holm      the step-down formula written out here, to 1e-12.
  Bootstrap (a) on the library's own resamples (their statistics are written out), the BCa
            interval recomputed here from Efron's formulas (bias from the share below the
            estimate, acceleration from the jackknife, quantiles interpolated linearly): to 1e-9
            of the interval width; (b) scipy.stats.bootstrap(method='BCa') with its own
            resamples: the endpoints differ by resampling noise only, so within 6 combined
            standard errors of a bootstrap quantile (sqrt(q (1 - q) / B) over the density of the
            resampled statistic, estimated from the resamples).
"""

import math
import os
import subprocess
import sys
import tempfile
import warnings

try:
    import numpy as np
    from scipy import stats
except ImportError as e:
    sys.exit("check_stats_scipy.py needs numpy and scipy (Debian: python3-numpy python3-scipy): %s" % e)

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def rel_close(a, b, rel, abs_tol=1e-15):
    return abs(a - b) <= max(rel * max(abs(a), abs(b)), abs_tol)


def text(values):
    return " ".join(repr(float(v)) for v in values)


def wilcoxon_cases(rng):
    cases = []
    for n in (5, 10, 20, 30, 31, 40, 50, 51, 80, 200):
        cases.append(("continuous n=%d" % n, rng.normal(0.3, 1.0, n) * 1e-3))
    for n in (10, 30, 31, 50, 51, 80):
        cases.append(("ties n=%d" % n, np.round(rng.normal(0.2, 1.0, n), 1)))
    for n in (10, 30, 31, 50, 51, 80):
        d = rng.normal(-0.3, 1.0, n)
        d[::7] = 0.0
        cases.append(("zeros n=%d" % n, d))
    cases.append(("centre n=4", np.array([1.0, -2.0, -3.0, 4.0])))  # W+ at the mean: p = 1
    return cases


def holm_direct(p):
    m = len(p)
    order = sorted(range(m), key=lambda i: p[i])
    adj, running = [0.0] * m, 0.0
    for k, i in enumerate(order):
        running = max(running, min(1.0, (m - k) * p[i]))
        adj[i] = running
    return adj


def bca_direct(boot, jack, estimate, level):
    """Efron's BCa interval from resampled statistics and jackknife values."""
    boot = np.asarray(boot)
    share = (np.sum(boot < estimate) + 0.5 * np.sum(boot == estimate)) / len(boot)
    z0 = stats.norm.ppf(share)
    u = np.mean(jack) - np.asarray(jack)
    a = np.sum(u ** 3) / (6.0 * np.sum(u ** 2) ** 1.5)
    alpha = 0.5 * (1.0 - level)
    qs = []
    for z in (stats.norm.ppf(alpha), stats.norm.ppf(1.0 - alpha)):
        qs.append(stats.norm.cdf(z0 + (z0 + z) / (1.0 - a * (z0 + z))))
    return [float(np.percentile(boot, 100.0 * q)) for q in qs], qs


def quantile_se(boot, q):
    """Standard error of the q-quantile of B resamples: sqrt(q (1 - q) / B) / density."""
    d = 0.01
    spread = np.percentile(boot, 100.0 * min(q + d, 1.0)) - np.percentile(boot, 100.0 * max(q - d, 0.0))
    return math.sqrt(q * (1.0 - q) / len(boot)) * spread / (2.0 * d)


def check_wilcoxon(name, d, got):
    n, n_zero, exact, ties, w_plus, _z, p2, p_less, p_greater = got
    exact, ties = exact == "1", ties == "1"
    nz = d[d != 0.0]
    check(int(n) == len(nz) and int(n_zero) == len(d) - len(nz), "%s: n %s, zeros %s" % (name, n, n_zero))
    want_exact = len(nz) <= 50 and len(nz) == len(d) and len(np.unique(np.abs(nz))) == len(nz)
    check(exact == want_exact, "%s: exact %s, expected %s" % (name, exact, want_exact))
    w_plus, p2, p_less, p_greater = float(w_plus), float(p2), float(p_less), float(p_greater)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if exact:
            sp = stats.wilcoxon(d)
            check(rel_close(p2, sp.pvalue, 1e-9), "%s: p %.17g, SciPy exact %.17g" % (name, p2, sp.pvalue))
            for alt, p in (("less", p_less), ("greater", p_greater)):
                s1 = stats.wilcoxon(d, alternative=alt)
                check(rel_close(p, s1.pvalue, 1e-9), "%s: p_%s %.17g, SciPy %.17g" % (name, alt, p, s1.pvalue))
                check(alt != "less" or s1.statistic == w_plus, "%s: W+ %g, SciPy %g" % (name, w_plus, s1.statistic))
            kind = "exact"
        else:
            sp = stats.wilcoxon(d, method="approx", correction=True)
            check(rel_close(p2, sp.pvalue, 1e-7), "%s: p %.17g, SciPy approx %.17g" % (name, p2, sp.pvalue))
            tail = "greater" if w_plus > len(nz) * (len(nz) + 1) / 4.0 else "less"
            s1 = stats.wilcoxon(d, method="approx", correction=True, alternative=tail)
            p = p_greater if tail == "greater" else p_less
            check(rel_close(p, s1.pvalue, 1e-7), "%s: p_%s %.17g, SciPy %.17g" % (name, tail, p, s1.pvalue))
            kind = "normal"
        default = stats.wilcoxon(d).pvalue
    note = "" if rel_close(default, p2, 1e-9) else "  (SciPy's default %.6g)" % default
    print("wilcoxon %-18s %-6s p = %.6g%s" % (name, kind, p2, note))


def check_interval(name, got, boot, jack, level, scipy_res):
    estimate, lo, hi, method = float(got[0]), float(got[1]), float(got[2]), got[3]
    check(method == "bca", "%s: method %s, expected bca" % (name, method))
    (dlo, dhi), qs = bca_direct(boot, jack, estimate, level)
    width = hi - lo
    check(abs(lo - dlo) <= 1e-9 * width and abs(hi - dhi) <= 1e-9 * width,
          "%s: [%.17g, %.17g], the BCa formula on the same resamples [%.17g, %.17g]" % (name, lo, hi, dlo, dhi))
    slo, shi = scipy_res.confidence_interval.low, scipy_res.confidence_interval.high
    tol = [6.0 * math.sqrt(2.0) * quantile_se(boot, q) for q in qs]
    check(abs(lo - slo) <= tol[0] and abs(hi - shi) <= tol[1],
          "%s: [%.6g, %.6g], SciPy BCa [%.6g, %.6g], tolerance %.3g, %.3g" % (name, lo, hi, slo, shi, *tol))
    print("bootstrap %-16s [%.5g, %.5g]  SciPy [%.5g, %.5g]  (|diff| %.2g, %.2g; tolerance %.2g, %.2g)"
          % (name, lo, hi, slo, shi, abs(lo - slo), abs(hi - shi), *tol))


def main(exe):
    rng = np.random.default_rng(20261218)
    wcases = wilcoxon_cases(rng)
    hcases = [rng.uniform(0, 1, m) ** 3 for m in (1, 3, 9, 20)]
    hcases.append(np.array([0.01, 0.04, 0.03, 0.04, 0.5, 0.0]))  # tied and zero p-values
    b_count, level = 20000, 0.95
    ccases = []
    for n in (12, 44):
        x = rng.gamma(2.0, 1.0, n)
        ccases.append(("mean n=%d" % n, "mean_ci", [x]))
        base = rng.gamma(4.0, 1.0, n)
        ccases.append(("improvement n=%d" % n, "improvement_ci", [base * rng.uniform(0.6, 1.1, n), base]))
    lines = ["wilcoxon " + text(d) for _, d in wcases] + ["holm " + text(p) for p in hcases]
    for k, (_, kind, data) in enumerate(ccases):
        head = "%s %d %d %r" % (kind, 100 + k, b_count, level)
        lines.append(head + " " + (text(data[0]) if kind == "mean_ci" else
                                   "%d %s %s" % (len(data[0]), text(data[0]), text(data[1]))))
    with tempfile.TemporaryDirectory(prefix="bacsim_stats_") as tmp:
        cases_path, out_path = os.path.join(tmp, "cases.txt"), os.path.join(tmp, "out.txt")
        with open(cases_path, "w") as f:
            f.write("\n".join(lines) + "\n")
        r = subprocess.run([exe, cases_path, out_path], capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            sys.exit("stats_values failed (%d): %s" % (r.returncode, r.stderr.strip()))
        with open(out_path) as f:
            out = [l.split() for l in f.read().splitlines()]
    rows = iter(out)
    for name, d in wcases:
        row = next(rows)
        check_wilcoxon(name, d, row[1:])
    for p in hcases:
        got = [float(v) for v in next(rows)[1:]]
        want = holm_direct(list(p))
        check(len(got) == len(want) and all(abs(a - b) <= 1e-12 for a, b in zip(got, want)),
              "holm %s: %s, the formula %s" % (list(p), got, want))
    print("holm: %d families as the step-down formula" % len(hcases))
    for k, (name, kind, data) in enumerate(ccases):
        got, boot = next(rows)[1:], [float(v) for v in next(rows)[1:]]
        n = len(data[0])
        if kind == "mean_ci":
            stat = lambda x, axis=-1: np.mean(x, axis=axis)
        else:
            stat = lambda m, b, axis=-1: 100.0 * (1.0 - np.sum(m, axis=axis) / np.sum(b, axis=axis))
        keep = [np.delete(np.arange(n), i) for i in range(n)]
        jack = [float(stat(*[a[idx] for a in data])) for idx in keep]
        res = stats.bootstrap(tuple(data), stat, n_resamples=b_count, confidence_level=level, method="BCa",
                              paired=len(data) > 1, vectorized=True, random_state=np.random.default_rng(7 + k))
        check_interval(name, got, boot, jack, level, res)
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("the statistics agree with SciPy %s" % __import__("scipy").__version__)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: check_stats_scipy.py STATS_VALUES_EXE")
    sys.exit(main(sys.argv[1]))
