#!/usr/bin/env python3
"""CTest check that no nan reaches the output of `bacsim fuse` (issue 23, point 3):

    test_cli_numbers.py BACSIM_EXE

A simulated dataset (synthetic camera) and its stage-A calibration. `fuse` of the clean track
exits 0 with no "nan" in any file or line; the same track with one gyro sample of imu1 set to
1e200 rad/s 2 s into the open loop (before: -nan for five methods at 2 and 5 s, the hybrids
silently gone) is refused with exit 1 naming the IMU, axis, sample and value, and writes nothing;
a sample of 150 rad/s (finite, above the 100 rad/s every stage allows) likewise."""

import os
import shutil
import subprocess
import sys
import tempfile

from cli_util import three_imu_scenario

SCENARIO = three_imu_scenario("{tracks: 1, aided_s: 4.0, open_loop_s: 5.0, calibration_s: 20.0, bac_window: 10}")

failures = []


def check(ok, what):
    print("%s: %s" % ("ok" if ok else "FAIL", what))
    if not ok:
        failures.append(what)


def run(exe, args, cwd):
    return subprocess.run([exe] + args, cwd=cwd, capture_output=True, text=True, timeout=600)


def corrupt(src, dst, value, t_s):
    """A copy of dataset src with imu1's x rate at the first sample at or after t_s (from the start) set to value."""
    shutil.copytree(src, dst)
    path = os.path.join(dst, "mav0", "imu1", "data.csv")
    with open(path) as f:
        lines = f.read().splitlines()
    t0 = int(lines[1].split(",")[0])
    for k in range(1, len(lines)):
        cells = lines[k].split(",")
        if int(cells[0]) - t0 >= int(t_s * 1e9):
            cells[1] = value
            lines[k] = ",".join(cells)
            break
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return k - 1  # the 0-based sample


def main():
    exe = os.path.abspath(sys.argv[1])
    work = tempfile.mkdtemp(prefix="bacsim_numbers_")
    try:
        with open(os.path.join(work, "t.yaml"), "w") as f:
            f.write(SCENARIO)
        r = run(exe, ["simulate", "t.yaml", "--out", "sim", "--calibration", "--quiet"], work)
        check(r.returncode == 0, "simulate: exit 0: %s" % r.stderr.strip())
        r = run(exe, ["calibrate", os.path.join("sim", "calibration"), "--out", "cal.yaml"], work)
        check(r.returncode == 0, "calibrate: exit 0: %s" % r.stderr.strip())
        fuse = ["--calib", "cal.yaml", "--aided-s", "4", "--open-loop-s", "5"]

        r = run(exe, ["fuse", "sim/track_000", "--out", "clean"] + fuse, work)
        check(r.returncode == 0, "fuse of the clean track: exit 0: %s" % r.stderr.strip())
        check("nan" not in r.stdout.lower(), "fuse of the clean track prints no nan")
        for name in sorted(os.listdir(os.path.join(work, "clean"))):
            with open(os.path.join(work, "clean", name)) as f:
                check("nan" not in f.read().lower(), "clean/%s holds no nan" % name)

        for value in ("1e200", "150"):
            bad = "bad_" + value
            k = corrupt(os.path.join(work, "sim", "track_000"), os.path.join(work, bad), value, 6.0)
            out = "out_" + value
            r = run(exe, ["fuse", bad, "--out", out] + fuse, work)
            text = r.stdout + r.stderr
            check(r.returncode == 1, "fuse with imu1 x = %s rad/s in the open loop: exit %d, want 1" % (value, r.returncode))
            check("nan" not in text.lower(), "... prints no nan: %r" % r.stdout[-300:])
            want = "stage C: rate of IMU 1 axis x at sample %d" % k
            check(want in r.stderr, "... names the sample (%r): %s" % (want, r.stderr.strip()))
            check("beyond 100 rad/s" in r.stderr, "... names the limit: %s" % r.stderr.strip())
            check(not os.path.exists(os.path.join(work, out)), "... writes nothing")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print("%d failures" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
