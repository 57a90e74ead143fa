#!/usr/bin/env python3
"""End to end: `bacsim run` on the paper's rig (synthetic reference, true calibration) with BAC's
replay criterion, under which online BAC (the streaming `bac_online`) makes batch BAC's choice:
its open-loop error equals `bac`'s to 1e-12 rad on every track at every horizon in tracks.csv.
Also: the literature's baselines are scored on every track and listed in summary.json.

  check_bac_online.py BACSIM SCENARIO_DIR
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

BASELINES = ("noise_weighted", "median_axes", "kf_virtual_gyro", "bac_online")


def main():
    bacsim, golden_dir = sys.argv[1], os.path.abspath(sys.argv[2])
    tmp = tempfile.mkdtemp(prefix="bacsim_bac_online_")
    try:
        scenario = os.path.join(tmp, "replay.yaml")
        with open(scenario, "w") as f:
            f.write("base: %s\nname: bac-online-replay\nprotocol: {tracks: 6, criterion: replay}\n"
                    % os.path.join(golden_dir, "paper-synthetic.yaml"))
        out = os.path.join(tmp, "run")
        cmd = [bacsim, "run", scenario, "--out", out, "--no-report", "--quiet", "--threads", "2"]
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            sys.exit("check_bac_online: %s failed (exit %d):\n%s" % (" ".join(cmd), r.returncode, r.stderr))
        err = {}
        with open(os.path.join(out, "tracks.csv")) as f:
            for row in csv.DictReader(f):
                err[(row["track"], row["method"], row["horizon_s"])] = float(row["angle_rad"])
        keys = [k for k in err if k[1] == "bac"]
        failures = []
        if len(keys) < 6 * 9:
            failures.append("only %d bac rows in tracks.csv" % len(keys))
        worst = 0.0
        for track, _, h in keys:
            for m in BASELINES:
                if (track, m, h) not in err:
                    failures.append("track %s: no %s at %s s" % (track, m, h))
            if (track, "bac_online", h) in err:
                d = abs(err[(track, "bac_online", h)] - err[(track, "bac", h)])
                worst = max(worst, d)
                if d > 1e-12:
                    failures.append("track %s at %s s: bac_online %.17g != bac %.17g" %
                                    (track, h, err[(track, "bac_online", h)], err[(track, "bac", h)]))
        with open(os.path.join(out, "summary.json")) as f:
            methods = [m["method"] for m in json.load(f)["methods"]]
        for m in BASELINES:
            if m not in methods:
                failures.append("summary.json lists no %s (methods: %s)" % (m, methods))
        for e in failures:
            print(e, file=sys.stderr)
        print("bac_online vs bac over %d track-horizons: largest difference %.3g rad" % (len(keys), worst))
        return 1 if failures else 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
