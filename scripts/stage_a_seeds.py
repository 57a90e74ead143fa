#!/usr/bin/env python3
"""Stage A against the constant C each calibration track supports, over many seeds:

    stage_a_seeds.py BACSIM [--seeds N] [--scales F,F,...] [--render]

For every shipped scenario (experiments/scenarios/*.yaml) and seeds 1..N, `bacsim run S --tracks 1`
(stage A, then one track); then the paper scenario swept over systematic_scale (each factor x
seeds 1..N, `bacsim sweep`). The camera is the synthetic one (camera.render: false) unless
--render. Prints one row per scenario / factor: runs whose stage A passed, the largest ratio of
an error to its tolerance (stage_a.json's description), and the failures; exit 1 when any failed.
"""

import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIOS = os.path.join(HERE, "..", "experiments", "scenarios")
RATIO = re.compile(r"worst error / tolerance ([0-9.eE+-]+) \((imu[0-9]+ [A-Za-z_]+\([^)]*\))\)")


def stage_a_of(folder):
    """(worst ratio, where) from the stage_a.json under folder, or (None, '')."""
    for path in glob.glob(os.path.join(folder, "**", "stage_a.json"), recursive=True):
        with open(path) as f:
            m = RATIO.search(f.read())
        if m:
            return float(m.group(1)), m.group(2)
    return None, ""


def one(exe, args, work):
    out = os.path.join(work, "out")
    shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([exe] + args + ["--out", out, "--tracks", "1", "--no-report", "--quiet", "--truth-cache", "off"],
                       capture_output=True, text=True, timeout=1800)
    ratio, where = stage_a_of(out)
    failed = [l for l in r.stderr.splitlines() if "stage A failed" in l]
    return r.returncode == 0, ratio, where, (failed[0][:200] if failed else r.stderr.strip()[-200:])


def row(name, results):
    ok = sum(1 for r in results.values() if r[0])
    ratios = [(r[1], r[2]) for r in results.values() if r[1] is not None]
    worst = max(ratios) if ratios else (float("nan"), "")
    fails = ["seed %d: %s" % (k, r[3]) for k, r in results.items() if not r[0]]
    print("| %s | %d/%d | %.3f (%s) |" % (name, ok, len(results), worst[0], worst[1]))
    for f in fails:
        print("    " + f)
    sys.stdout.flush()
    return ok == len(results)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("bacsim")
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--scales", default="0,1,2,3,4")
    p.add_argument("--render", action="store_true")
    a = p.parse_args()
    work = tempfile.mkdtemp(prefix="bacsim_stage_a_")
    all_ok = True
    try:
        print("| scenario | stage A passed | worst error / tolerance |\n|---|---|---|")
        for path in sorted(glob.glob(os.path.join(SCENARIOS, "*.yaml"))):
            name = os.path.splitext(os.path.basename(path))[0]
            scenario = os.path.join(work, name + ".yaml")
            with open(scenario, "w") as f:
                f.write("base: %s\n" % os.path.abspath(path) + ("" if a.render else "camera: {render: false}\n"))
            results = {k: one(a.bacsim, ["run", scenario, "--seed", str(k)], work) for k in range(1, a.seeds + 1)}
            all_ok &= row(name, results)
        for factor in a.scales.split(","):
            sets = ["--set", "systematic_scale=" + factor] + ([] if a.render else ["--set", "camera.render=false"])
            results = {k: one(a.bacsim, ["sweep", "paper", "--seed", str(k)] + sets, work) for k in range(1, a.seeds + 1)}
            all_ok &= row("paper, systematic_scale=" + factor, results)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0 if all_ok else 1


if __name__ == "__main__":
    sys.exit(main())
