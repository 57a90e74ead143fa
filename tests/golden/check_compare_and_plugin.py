#!/usr/bin/env python3
"""End-to-end: the example plug-in estimator is scored by `run` and `compare` like a built-in
method, `bacsim compare` passes two runs of the same code, flags a deliberately degraded BAC
(protocol.bac_window: 2) as significantly worse with exit status 3 naming it, and refuses two
runs of different truths naming the differing key.
Usage: check_compare_and_plugin.py BACSIM_WITH_EXAMPLES"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def sh(cmd, expect=0):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != expect:
        sys.exit("%s: exit %d, expected %d\nstdout:\n%s\nstderr:\n%s"
                 % (" ".join(cmd), r.returncode, expect, r.stdout, r.stderr))
    return r


def main():
    bacsim = sys.argv[1]
    tmp = tempfile.mkdtemp(prefix="bacsim_compare_")
    try:
        # The paper rig, synthetic reference, true calibration, 44 tracks (as in docs/extending.md).
        golden = os.path.join(HERE, "paper-synthetic.yaml")
        scen = {}
        for name, extra in (("base", "protocol: {tracks: 44, stage_a: truth}\n"),
                            ("w2", "protocol: {tracks: 44, stage_a: truth, bac_window: 2}\n"),
                            ("other_truth", "protocol: {tracks: 44, stage_a: truth}\nseed: 7\n")):
            path = os.path.join(tmp, name + ".yaml")
            with open(path, "w") as f:
                f.write("base: %s\n%s" % (golden, extra))
            scen[name] = path
        base = scen["base"]
        runs = {}
        for name, sc in (("a", base), ("b", base), ("w2", scen["w2"]), ("other", scen["other_truth"])):
            runs[name] = os.path.join(tmp, name)
            sh([bacsim, "run", sc, "--out", runs[name], "--no-report", "--quiet", "--threads", "2"])
        with open(os.path.join(runs["a"], "summary.json")) as f:
            methods = [m["method"] for m in json.load(f)["methods"]]
        for m in ("best_imu", "mse_weighted", "pruned_ave"):
            if m not in methods:
                sys.exit("method %s not in the summary: %s" % (m, methods))
        same = sh([bacsim, "compare", runs["a"], runs["b"]], expect=0)
        if "no method is significantly worse" not in same.stdout or "best_imu" not in same.stdout:
            sys.exit("compare of identical runs:\n" + same.stdout)
        worse = sh([bacsim, "compare", runs["a"], runs["w2"]], expect=3)
        if "bac" not in worse.stderr.split(":")[-1] or "protocol.bac_window: 30 vs 2" not in worse.stdout:
            sys.exit("degraded BAC not caught:\nstdout:\n%s\nstderr:\n%s" % (worse.stdout, worse.stderr))
        refused = sh([bacsim, "compare", runs["a"], runs["other"]], expect=1)
        if "do not share their truth" not in refused.stderr or "seed: 1 vs 7" not in refused.stderr:
            sys.exit("different truths not refused by key:\n" + refused.stderr)
        print(worse.stdout)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
