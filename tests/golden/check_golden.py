#!/usr/bin/env python3
"""Regression suite: runs each tests/golden/*.yaml scenario with `bacsim run` and compares its
summary.json with tests/golden/<name>.summary.json.

What must match:
  exactly   - track counts, exclusions, horizons, the methods and their order, every verdict,
              better_up_to_s, axis-usage counts (deterministic integer or categorical results);
  numbers   - every mean / median / p95 error and improvement. The run is deterministic (same
              seeds, any thread count), so by default to 1e-9 relative: any change of the code
              that moves a result fails. With --statistical (another compiler or libm, where the
              simulation itself may round differently) within a tenth of the golden statistic's
              own 95 % bootstrap CI half-width, the uncertainty the run itself reports: a change
              below that is not one the statistics could show.

Refresh after an intended change (and say why in the commit):
  python3 tests/golden/check_golden.py --bacsim build/experiments/bacsim --refresh
Exit status 1 on a mismatch, naming scenario, method, horizon and field.
"""
import argparse
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def close(a, b, tol):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= max(tol, 1e-9 * max(abs(a), abs(b)), 1e-15)


def half_width(ci):
    if not ci or ci.get("lo") is None or ci.get("hi") is None:
        return 0.0
    return 0.5 * (ci["hi"] - ci["lo"])


def compare(name, gold, new, statistical=False):
    errors = []
    share = 0.1 if statistical else 0.0

    def fail(where, what):
        errors.append("%s: %s: %s" % (name, where, what))

    for key in ("tracks", "test_horizons_s", "report_horizons_s"):
        if gold.get(key) != new.get(key):
            fail(key, "%s != golden %s" % (new.get(key), gold.get(key)))
    gm = {m["method"]: m for m in gold["methods"]}
    nm = {m["method"]: m for m in new["methods"]}
    if list(gm) != list(nm):
        fail("methods", "%s != golden %s" % (list(nm), list(gm)))
    for method, g in gm.items():
        n = nm.get(method)
        if n is None:
            continue
        if g.get("better_up_to_s") != n.get("better_up_to_s"):
            fail(method, "better_up_to_s %s != golden %s" % (n.get("better_up_to_s"), g.get("better_up_to_s")))
        for gh, nh in zip(g["horizons"], n["horizons"]):
            where = "%s at %g s" % (method, gh["horizon_s"])
            if gh.get("verdict") != nh.get("verdict"):
                fail(where, "verdict '%s' != golden '%s'" % (nh.get("verdict"), gh.get("verdict")))
            # Errors: a tenth of the CI half-width of the mean difference (the paired statistic).
            tol_rad = share * half_width(gh.get("mean_diff_ci"))
            for key in ("mean_rad", "median_rad", "p95_rad"):
                if not close(gh.get(key), nh.get(key), tol_rad):
                    fail(where, "%s %r != golden %r (tolerance %.3g)" % (key, nh.get(key), gh.get(key), tol_rad))
            tol_pct = share * half_width(gh.get("improvement_ci"))
            if not close(gh.get("improvement_pct"), nh.get("improvement_pct"), tol_pct):
                fail(where, "improvement_pct %r != golden %r (tolerance %.3g)"
                     % (nh.get("improvement_pct"), gh.get("improvement_pct"), tol_pct))
    if gold.get("axis_usage") != new.get("axis_usage"):
        fail("axis_usage", "differs from golden")
    return errors


def reduce(summary):
    """What the suite keeps: the tested and reported horizons of every method (the curve points
    between them follow from the same code), no metadata (timings, paths, versions)."""
    summary.pop("metadata", None)
    keep = set(summary.get("test_horizons_s", [])) | set(summary.get("report_horizons_s", []))
    summary.pop("horizons_s", None)
    for m in summary.get("methods", []):
        m["horizons"] = [h for h in m["horizons"] if h["horizon_s"] in keep]
    return summary


def run(bacsim, scenario, out):
    cmd = [bacsim, "run", scenario, "--out", out, "--no-report", "--quiet", "--threads", "2"]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("check_golden: %s failed (exit %d):\n%s" % (" ".join(cmd), r.returncode, r.stderr))
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bacsim", required=True, help="the bacsim executable")
    ap.add_argument("--refresh", action="store_true", help="rewrite the golden summaries")
    ap.add_argument("--statistical", action="store_true",
                    help="numbers within a tenth of their CI half-width instead of 1e-9 relative")
    ap.add_argument("scenarios", nargs="*", help="golden scenario files (default: all in tests/golden)")
    args = ap.parse_args()
    scenarios = args.scenarios or sorted(glob.glob(os.path.join(HERE, "*.yaml")))
    errors = []
    tmp = tempfile.mkdtemp(prefix="bacsim_golden_")
    try:
        for sc in scenarios:
            name = os.path.splitext(os.path.basename(sc))[0]
            golden = os.path.join(HERE, name + ".summary.json")
            new = reduce(run(args.bacsim, sc, os.path.join(tmp, name)))
            if args.refresh:
                text = json.dumps(new, indent=0, sort_keys=True) + "\n"
                with open(golden + ".tmp", "w") as f:
                    f.write(text)
                os.replace(golden + ".tmp", golden)
                print("refreshed", golden)
                continue
            if not os.path.exists(golden):
                errors.append("%s: no golden summary %s (run with --refresh)" % (name, golden))
                continue
            with open(golden) as f:
                found = compare(name, reduce(json.load(f)), new, args.statistical)
            errors += found
            print("%s: %s" % (name, "ok" if not found else "%d mismatches" % len(found)))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for e in errors:
        print(e, file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
