#!/usr/bin/env python3
"""CTest check of `bacsim evaluate`, `calibrate` and `fuse` on plain recordings through the real
command line:

    test_cli_evaluate.py BACSIM_EXE

Recordings from `bacsim simulate` with the simulator's own files removed (no bacsim_truth.yaml,
no truth.csv: what a real recording holds), the ground truth moved onto a clock of its own. Checks:
- evaluate: exit 0, every stream's clock printed with its peak, the ground truth's offset found
  (0.25 s), the self-check passed, calib.yaml and calib-imu.yaml written, and summary.json holding
  the clocks;
- the same recording with the ground truth's offset declared wrong (--time-offset
  ground_truth=0): exit 3, the self-check's finding on stderr naming the clock, the verdict
  withheld in summary.json; with --accept-suspect exit 0 and still withheld;
- a malformed --time-offset: exit 2 naming the option; an unknown stream: exit 1 naming it;
- calibrate on the plain calibration recording writes calib.yaml that evaluate --calib takes;
- fuse on the plain recording with that file: exit 0, scores printed;
- fuse on a simulated dataset whose gyros all read 0, or whose attitude0 quaternions are in
  x, y, z, w order: the self-check refuses it, exit 3;
- evaluate with a calibration recording whose reference is rotated by 173 deg: exit 3.
"""

import json
import math
import os
import shutil
import sys
import tempfile

from cli_util import check, finish, run, three_imu_scenario

SCENARIO = three_imu_scenario("{tracks: 1, aided_s: 10.0, open_loop_s: 10.0, calibration_s: 20.0, bac_window: 10}")

WINDOWS = ["--aided-s", "6", "--open-loop-s", "3", "--no-report"]
GT_SHIFT_NS = 250000000  # the ground truth's clock: 0.25 s ahead of imu0's


def rewrite_rows(path, change):
    """Rewrites every data row of a CSV (the header kept) through change(fields) -> fields."""
    with open(path) as f:
        lines = f.read().splitlines()
    rows = [lines[0]] + [",".join(change(l.split(","))) for l in lines[1:]]
    with open(path, "w") as f:
        f.write("\n".join(rows) + "\n")


def rotated(fields, angle_rad):
    """q_w, q_x, q_y, q_z at fields[1:5] times a rotation about x (the body frame turned)."""
    w1, x1, y1, z1 = (float(v) for v in fields[1:5])
    w2, x2 = math.cos(angle_rad / 2), math.sin(angle_rad / 2)
    q = [w1 * w2 - x1 * x2, w1 * x2 + x1 * w2, y1 * w2 + z1 * x2, z1 * w2 - y1 * x2]
    return fields[:1] + ["%.17g" % v for v in q] + fields[5:]


def make_plain(sim_dir, out_dir):
    """A copy of a simulated dataset as a real recording holds it: no simulator truth files, and
    the ground truth stamped on its own clock (GT_SHIFT_NS later)."""
    shutil.copytree(sim_dir, out_dir)
    mav0 = os.path.join(out_dir, "mav0")
    os.remove(os.path.join(mav0, "bacsim_truth.yaml"))
    for root, _, files in os.walk(mav0):
        for f in files:
            if f == "truth.csv":
                os.remove(os.path.join(root, f))
    gt = os.path.join(mav0, "state_groundtruth_estimate0", "data.csv")
    with open(gt) as f:
        lines = f.read().splitlines()
    out = [lines[0]]
    for line in lines[1:]:
        stamp, rest = line.split(",", 1)
        out.append("%d,%s" % (int(stamp) + GT_SHIFT_NS, rest))
    with open(gt, "w") as f:
        f.write("\n".join(out) + "\n")


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_cli_evaluate_")
    try:
        with open(os.path.join(work, "t.yaml"), "w") as f:
            f.write(SCENARIO)
        r = run(exe, ["simulate", "t.yaml", "--out", "sim", "--calibration", "--seed", "4", "--tracks", "1"], work)
        check(r.returncode == 0, "simulate: exit 0: %s" % r.stderr.strip())
        make_plain(os.path.join(work, "sim", "track_000"), os.path.join(work, "rec"))
        make_plain(os.path.join(work, "sim", "calibration"), os.path.join(work, "cal"))

        # evaluate: clocks with their peaks, the ground truth's own offset, the self-check passed.
        r = run(exe, ["evaluate", "rec", "--out", "ok", "--calibration", "cal"] + WINDOWS, work)
        check(r.returncode == 0, "evaluate: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        check("recording rec:" in r.stdout and "calibration recording cal:" in r.stdout,
              "both recordings' contents printed: %s" % r.stdout[:400])
        check("  imu1: " in r.stdout and "estimated; peak" in r.stdout, "IMU clocks with peaks: %s" % r.stdout[:800])
        gt_line = [l for l in r.stdout.splitlines() if l.startswith("  ground_truth: ")]
        check(len(gt_line) >= 1, "the ground truth's clock printed: %s" % r.stdout[:1200])
        if gt_line:
            ms = float(gt_line[0].split()[1])
            # t_gt = t_imu0 + offset: the ground truth is 250 ms late on imu0's clock.
            check(abs(ms - 250.0) < 0.5, "ground truth offset 250 ms within 0.5 ms, got %s" % gt_line[0])
        for f in ("calib.yaml", "calib-imu.yaml", "calib-bias.csv", "summary.json", "tracks.csv"):
            check(os.path.isfile(os.path.join(work, "ok", f)), "evaluate wrote %s" % f)
        with open(os.path.join(work, "ok", "summary.json")) as f:
            summary = json.load(f)
        md = summary.get("metadata", {})
        check("time_offset_ground_truth" in md and "peak" in md.get("time_offset_ground_truth", ""),
              "summary.json holds the ground truth's clock with its peak: %s" % md.get("time_offset_ground_truth"))
        check(md.get("self_check", "").startswith("passed"), "self-check passed: %s" % md.get("self_check"))
        check(summary.get("verdict_withheld") == [], "no verdict withheld: %s" % summary.get("verdict_withheld"))

        # The ground truth's offset declared wrong: the self-check refuses, exit 3.
        bad = ["evaluate", "rec", "--out", "bad", "--calibration", "cal", "--time-offset", "ground_truth=0"] + WINDOWS
        r = run(exe, bad, work)
        check(r.returncode == 3, "wrong clock: exit 3, got %d: %s" % (r.returncode, r.stderr.strip()))
        check("cannot be right" in r.stderr and "clock offset" in r.stderr,
              "the finding names the clock: %s" % r.stderr.strip()[-800:])
        with open(os.path.join(work, "bad", "summary.json")) as f:
            summary = json.load(f)
        check(len(summary.get("verdict_withheld", [])) >= 1, "verdict withheld in summary.json")
        r = run(exe, bad[:3] + ["bad2"] + bad[4:] + ["--accept-suspect"], work)
        check(r.returncode == 0, "--accept-suspect: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        with open(os.path.join(work, "bad2", "summary.json")) as f:
            check(len(json.load(f).get("verdict_withheld", [])) >= 1, "--accept-suspect: still withheld")

        # Bad --time-offset values.
        r = run(exe, ["evaluate", "rec", "--out", "x", "--time-offset", "imu1:0.2"] + WINDOWS, work)
        check(r.returncode == 2 and "--time-offset" in r.stderr, "malformed --time-offset: exit 2: %d %s"
              % (r.returncode, r.stderr.strip()))
        r = run(exe, ["evaluate", "rec", "--out", "x", "--time-offset", "imu7=0.2"] + WINDOWS, work)
        check(r.returncode == 1 and "imu7" in r.stderr and "no such stream" in r.stderr,
              "unknown stream named: %d %s" % (r.returncode, r.stderr.strip()))
        check(not os.path.exists(os.path.join(work, "x")), "nothing written for bad options")

        # calibrate on the plain calibration recording, then evaluate --calib and fuse with it.
        # calibrate creates no folder for --out (issue 23): a missing one is refused, named.
        r = run(exe, ["calibrate", "cal", "--out", "c/calib.yaml"], work)
        check(r.returncode == 1 and "c/calib.yaml: the folder c does not exist" in r.stderr,
              "calibrate refuses a missing folder: %d %s" % (r.returncode, r.stderr.strip()))
        os.makedirs(os.path.join(work, "c"))
        r = run(exe, ["calibrate", "cal", "--out", "c/calib.yaml"], work)
        check(r.returncode == 0, "calibrate on a recording: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        for f in ("calib.yaml", "calib-bias.csv", "calib-imu.yaml"):
            check(os.path.isfile(os.path.join(work, "c", f)), "calibrate wrote %s" % f)
        r = run(exe, ["evaluate", "rec", "--out", "with_calib", "--calib", "c/calib.yaml"] + WINDOWS, work)
        check(r.returncode == 0, "evaluate --calib: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        r = run(exe, ["fuse", "rec", "--calib", "c/calib.yaml", "--out", "fused", "--aided-s", "6",
                      "--open-loop-s", "3"], work)
        check(r.returncode == 0, "fuse on a recording: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        check("scored against ground truth" in r.stdout and "  ave " in r.stdout, "fuse prints scores: %s"
              % r.stdout[-600:])

        # fuse on a simulated dataset whose gyros read 0: scores that cannot be right, exit 3.
        os.makedirs(os.path.join(work, "sc"))  # calibrate --out names a file: its folder must exist
        r = run(exe, ["calibrate", "sim/calibration", "--out", "sc/calib.yaml"], work)
        check(r.returncode == 0, "calibrate a simulated dataset: exit 0: %s" % r.stderr.strip())
        zero = os.path.join(work, "zero")
        shutil.copytree(os.path.join(work, "sim", "track_000"), zero)
        for i in range(3):
            p = os.path.join(zero, "mav0", "imu%d" % i, "data.csv")
            with open(p) as f:
                lines = f.read().splitlines()
            rows = [lines[0]] + [",".join([l.split(",")[0], "0", "0", "0"] + l.split(",")[4:]) for l in lines[1:]]
            with open(p, "w") as f:
                f.write("\n".join(rows) + "\n")
        fuse = ["fuse", "sim/track_000", "--calib", "sc/calib.yaml", "--out", "fz0", "--aided-s", "8", "--open-loop-s", "4"]
        r = run(exe, fuse, work)
        check(r.returncode == 0, "fuse on the simulated dataset: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        r = run(exe, [fuse[0], "zero"] + fuse[2:5] + ["fz1"] + fuse[6:], work)
        check(r.returncode == 3 and "cannot be right" in r.stderr and "do not follow the reference" in r.stderr,
              "fuse with zero gyros: exit 3 and the finding, got %d: %s" % (r.returncode, r.stderr.strip()[-600:]))

        # The reference's quaternions in x, y, z, w order: exit 3.
        xyzw = os.path.join(work, "xyzw")
        shutil.copytree(os.path.join(work, "sim", "track_000"), xyzw)
        rewrite_rows(os.path.join(xyzw, "mav0", "attitude0", "data.csv"), lambda f: [f[0], f[2], f[3], f[4], f[1]] + f[5:])
        r = run(exe, [fuse[0], "xyzw"] + fuse[2:5] + ["fz2"] + fuse[6:], work)
        check(r.returncode == 3 and "cannot be right" in r.stderr,
              "fuse with x, y, z, w quaternions: exit 3, got %d: %s" % (r.returncode, r.stderr.strip()[-600:]))

        # A calibration recording whose reference is turned by 173 deg: stage A absorbs it into
        # R_m_i, and the evaluated recording's scores cannot be right: exit 3.
        cal173 = os.path.join(work, "cal173")
        shutil.copytree(os.path.join(work, "cal"), cal173)
        rewrite_rows(os.path.join(cal173, "mav0", "attitude0", "data.csv"), lambda f: rotated(f, math.radians(173)))
        r = run(exe, ["evaluate", "rec", "--out", "e173", "--calibration", "cal173"] + WINDOWS, work)
        check(r.returncode == 3 and "cannot be right" in r.stderr,
              "evaluate after a 173 deg calibration reference: exit 3, got %d: %s" % (r.returncode, r.stderr.strip()[-600:]))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
