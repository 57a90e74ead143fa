#!/usr/bin/env python3
"""A sweep whose second point fails its stage A (IMU a's drift scaled by 100, reference 0.005 deg: the true C(t) moves about its constant fit by more than stage A's check allows; at 30 the sandwich covariance of stage A covers the drift and the point passes):

    test_cli_sweep_withheld.py BACSIM

The point is recorded as withheld with its reason (point_failed.txt, sweep.csv, sweep.json), the
first point is run and tabulated, sweep.html says withheld and why, the exit status is 3 and
stderr names the failed point; `summarize` and `summarize --allow-missing` of the folder work, and
--resume gives the same tables."""

import csv
import json
import os
import shutil
import sys
import tempfile

from cli_util import FRAGILE_STAGE_A_SCENARIO, check, finish, run

FAILED = "01_systematic_scale=100"
GOOD = "00_systematic_scale=0"


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def check_folder(out, what):
    rows = list(csv.DictReader(open(os.path.join(out, "sweep.csv"), encoding="utf-8")))
    failed = [r for r in rows if r["point"] == "1"]
    good = [r for r in rows if r["point"] == "0"]
    check(len(failed) == 1 and failed[0]["verdict"] == "point failed" and failed[0]["method"] == "",
          "%s: sweep.csv has one 'point failed' row for point 1: %s" % (what, failed))
    check(len(good) > 0 and all(r["verdict"] != "point failed" for r in good),
          "%s: sweep.csv has point 0's rows" % what)
    grid = json.loads(read(os.path.join(out, "sweep.json")))
    p0, p1 = grid["points"]
    check(p0["failure"] is None, "%s: point 0 has no failure in sweep.json" % what)
    check(isinstance(p1["failure"], str) and "stage A failed" in p1["failure"],
          "%s: sweep.json names point 1's stage A failure: %r" % (what, p1["failure"]))
    page = read(os.path.join(out, "sweep.html"))
    check("withheld" in page and "stage A failed" in page and "1 of 2 points" in page,
          "%s: sweep.html says the point is withheld and why" % what)
    check("0000" not in page and "too few tracks" in page, "%s: verdicts in words on sweep.html" % what)


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_sweep_withheld_")
    try:
        scen = os.path.join(work, "s.yaml")
        with open(scen, "w", encoding="utf-8") as f:
            f.write(FRAGILE_STAGE_A_SCENARIO)
        out = os.path.join(work, "sweep")
        args = ["sweep", scen, "--out", out, "--set", "systematic_scale=0,100", "--quiet", "--threads", "2"]
        r = run(exe, args, work)
        check(r.returncode == 3, "sweep exit status 3, got %d: %s" % (r.returncode, r.stderr[-2000:]))
        check("points failed and withheld" in r.stderr and FAILED in r.stderr and "stage A failed" in r.stderr,
              "stderr names the failed point and why: %s" % r.stderr[-2000:])
        check("withheld: the point failed (stage A failed" in r.stdout, "stdout table says withheld: " + r.stdout)
        reason = os.path.join(out, "points", FAILED, "point_failed.txt")
        check(os.path.isfile(reason) and read(reason).startswith("stage A failed"),
              "points/%s/point_failed.txt holds the reason" % FAILED)
        check(not os.path.exists(os.path.join(out, "points", GOOD, "point_failed.txt")),
              "the good point has no failure record")
        check(os.path.isfile(os.path.join(out, "points", GOOD, "summary.json")), "the good point ran")
        check_folder(out, "sweep")

        for extra in ([], ["--allow-missing"]):
            os.remove(os.path.join(out, "sweep.html"))
            r = run(exe, ["summarize", out] + extra, work)
            what = " ".join(["summarize"] + extra)
            check(r.returncode == 0, "%s: exit 0, got %d: %s" % (what, r.returncode, r.stderr[-2000:]))
            check("points withheld" in r.stderr and FAILED in r.stderr, "%s names the withheld point: %s"
                  % (what, r.stderr[-2000:]))
            check_folder(out, what)

        r = run(exe, args + ["--resume"], work)
        check(r.returncode == 3, "resumed sweep: exit 3, got %d: %s" % (r.returncode, r.stderr[-2000:]))
        check_folder(out, "resumed sweep")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: test_cli_sweep_withheld.py BACSIM")
    sys.exit(main(sys.argv[1]))
