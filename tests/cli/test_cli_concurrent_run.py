#!/usr/bin/env python3
"""CTest check that two processes on one run folder never both finish without a summary:

    test_cli_concurrent_run.py BACSIM_EXE

`bacsim run` and `bacsim run --resume` of the same folder started together (the second as soon as
the first has written run.json), one thread each, on a short synthetic-camera scenario: the two
share the tracks through the per-track locks, so each finds tracks the other holds. Both must exit
0, and summary.json must exist afterwards, written by whichever finished the last track (issue 23,
point 7: before, each left the summary to the other). Repeated a few times, the interleaving
differing from round to round; the summary of every round equals a single process's."""

import os
import shutil
import subprocess
import sys
import tempfile

from cli_util import three_imu_scenario
import time

SCENARIO = three_imu_scenario("{tracks: 6, aided_s: 4.0, open_loop_s: 2.0, calibration_s: 20.0, bac_window: 10}")

ROUNDS = 4


def main():
    exe = sys.argv[1]
    failures = []
    tmp = tempfile.mkdtemp(prefix="bacsim_concurrent_")
    try:
        scenario = os.path.join(tmp, "s.yaml")
        with open(scenario, "w") as f:
            f.write(SCENARIO)
        single = os.path.join(tmp, "single")
        r = subprocess.run([exe, "run", scenario, "--out", single, "--no-report", "--quiet"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            print("single run failed:", r.stdout, r.stderr)
            return 1
        with open(os.path.join(single, "summary.json"), "rb") as f:
            want = f.read()
        for k in range(ROUNDS):
            out = os.path.join(tmp, "both%d" % k)
            first = subprocess.Popen([exe, "run", scenario, "--out", out, "--no-report", "--threads", "1"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            deadline = time.time() + 60
            while not os.path.exists(os.path.join(out, "run.json")) and time.time() < deadline:
                time.sleep(0.005)
            second = subprocess.Popen([exe, "run", scenario, "--out", out, "--resume", "--no-report", "--threads", "1"],
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            outs = [p.communicate(timeout=300) for p in (first, second)]
            codes = [first.returncode, second.returncode]
            log = "\n".join("--- %s:\n%s%s" % (who, o, e) for who, (o, e) in zip(("run", "run --resume"), outs))
            if codes != [0, 0]:
                failures.append("round %d: exit statuses %s, want [0, 0]\n%s" % (k, codes, log))
                continue
            summary = os.path.join(out, "summary.json")
            if not os.path.exists(summary):
                failures.append("round %d: both exited 0 and neither wrote summary.json\n%s" % (k, log))
                continue
            with open(summary, "rb") as f:
                if f.read() != want:
                    failures.append("round %d: summary.json differs from a single process's" % k)
            print("round %d: summary written; %s" % (k, " | ".join(o.splitlines()[0] if o else "" for o, _ in outs)))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for f in failures:
        print("FAIL:", f)
    print("%d failures" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
