#!/usr/bin/env python3
"""Stage A judged against the constant C the calibration track supports (issue 21, point 1):

    test_cli_stage_a.py BACSIM_EXE SCENARIOS_DIR

- `bacsim run paper --seed 4, 5, 6` (synthetic camera, one track): stage A passes, exit 0 (seed 5
  failed against the nominal C0 before: imu1 C(0,0) 1.2 % off, the drifting scale's doing);
- `bacsim simulate paper --calibration --seed 5` then `bacsim calibrate`: passes, and
  bacsim_truth.yaml states the constant C the check used beside the nominal C0;
- `bacsim fuse` of the simulated track with that calibration passes (it failed against C0), and
  with imu1's C(0,0) 5 % off it exits 3 naming it;
- the same calibration dataset with its reference turned by 173 deg: exit 3, R_m_i named;
- a C that jumps by 20 % half way through the calibration track (a schedule step of imu1):
  `bacsim run` exits 3 naming the spread no constant C stands for; its calib.yaml is not written.
"""

import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_util import check, finish, run  # noqa: E402
from test_cli_evaluate import rewrite_rows, rotated  # noqa: E402

import math  # noqa: E402


def main(exe, scenarios):
    work = tempfile.mkdtemp(prefix="bacsim_cli_stage_a_")
    try:
        paper = os.path.join(work, "paper.yaml")
        with open(paper, "w") as f:
            f.write("base: %s\ncamera: {render: false}\n" % os.path.join(os.path.abspath(scenarios), "paper.yaml"))
        common = ["--tracks", "1", "--no-report", "--quiet", "--truth-cache", "off"]
        for seed in ("4", "5", "6"):
            r = run(exe, ["run", paper, "--out", "run" + seed, "--seed", seed] + common, work)
            check(r.returncode == 0 and "stage A failed" not in r.stderr,
                  "run paper --seed %s: exit 0, got %d: %s" % (seed, r.returncode, r.stderr.strip()[-600:]))

        r = run(exe, ["simulate", paper, "--out", "sim", "--seed", "5", "--calibration", "--quiet"], work)
        check(r.returncode == 0, "simulate --calibration: exit %d: %s" % (r.returncode, r.stderr.strip()[-400:]))
        cal = os.path.join(work, "sim", "calibration")
        with open(os.path.join(cal, "mav0", "bacsim_truth.yaml")) as f:
            truth = f.read()
        check("C_constant_fit:" in truth and "C_constant_fit_spread:" in truth and "constant_fit_span_s:" in truth,
              "bacsim_truth.yaml states the constant C fit and its spread")
        r = run(exe, ["calibrate", cal, "--out", "calib.yaml"], work)
        check(r.returncode == 0 and "stage A check: worst error / tolerance" in r.stdout,
              "calibrate seed 5: exit 0, got %d: %s %s" % (r.returncode, r.stdout[-300:], r.stderr.strip()[-600:]))

        # fuse judges the calibration against the fused track's constant C, widened by how far
        # the systematic errors move C from C0 (seed 5 failed against C0 before: imu1 C(0,0)).
        track = os.path.join(work, "sim", "track_000")
        r = run(exe, ["fuse", track, "--calib", "calib.yaml", "--out", "fused"], work)
        check(r.returncode == 0 and "stage A failed" not in r.stderr,
              "fuse seed 5 with its calibration: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()[-600:]))
        with open(os.path.join(work, "calib.yaml")) as f:
            text = f.read()
        head, imu1 = text.split("\nimu1:\n", 1)
        c_line = imu1.split("\n", 2)[1]
        check(c_line.startswith("  C: [["), "imu1's C line found in calib.yaml: %r" % c_line)
        c00 = c_line[len("  C: [["):].split(",")[0]
        off = c_line.replace(c00, repr(float(c00) * 1.05), 1)
        with open(os.path.join(work, "calib_off.yaml"), "w") as f:  # its bias_file stays calib-bias.csv
            f.write(head + "\nimu1:\n" + imu1.replace(c_line, off, 1))
        r = run(exe, ["fuse", track, "--calib", "calib_off.yaml", "--out", "fused_off"], work)
        check(r.returncode == 3 and "stage A failed: imu1: C(0,0)" in r.stderr and "drift from C0" in r.stderr,
              "fuse with imu1's C(0,0) 5 %% off: exit 3 naming it, got %d: %s" % (r.returncode, r.stderr.strip()[-600:]))

        cal173 = os.path.join(work, "cal173")
        shutil.copytree(cal, cal173)
        rewrite_rows(os.path.join(cal173, "mav0", "attitude0", "data.csv"), lambda f: rotated(f, math.radians(173)))
        r = run(exe, ["calibrate", cal173, "--out", "calib173.yaml"], work)
        check(r.returncode == 3 and "stage A failed: imu0: R_m_i is 17" in r.stderr and "deg from the truth" in r.stderr,
              "calibrate, reference turned by 173 deg: exit 3, got %d: %s" % (r.returncode, r.stderr.strip()[-600:]))
        check(not os.path.exists(os.path.join(work, "calib173.yaml")), "no calib173.yaml from a failed stage A")

        jump = os.path.join(work, "jump.yaml")
        with open(jump, "w") as f:
            f.write("base: %s\nimus:\n  - base_imu: imu0\n  - base_imu: imu1\n"
                    "    schedule: [{t_s: 30.0, scale: [0.2, 0.2, 0.2]}]\n  - base_imu: imu2\n" % paper)
        r = run(exe, ["run", jump, "--out", "run_jump"] + common, work)
        check(r.returncode == 3 and "stage A failed: imu1: " in r.stderr and "no constant C stands for it" in r.stderr,
              "run with a 20 %% scale jump: exit 3, got %d: %s" % (r.returncode, r.stderr.strip()[-600:]))
        check(not os.path.exists(os.path.join(work, "run_jump", "calib.yaml")), "no calib.yaml after the jump")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
