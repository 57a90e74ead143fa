#!/usr/bin/env python3
"""CTest check of `--format` (data/recording_source.h) through the real command line:

    test_cli_format.py BACSIM_EXE

On a `bacsim simulate` dataset (format bacsim by detection) and its copy without the simulator's
files (euroc by detection). Checks:
- evaluate --format euroc and --format bacsim of the simulated dataset write the same tracks.csv
  and summary.json as the default (auto), byte for byte: both formats read the same measurements;
- calibrate and fuse: auto on the dataset takes the simulator's path (camchain written, BAC axes
  printed); --format euroc on the same folder reads it as a plain recording (no camchain, scored
  against the ground truth through evaluate's reader); fuse --online --format euroc streams it;
- --format tum: exit 2, the known formats listed; --format bacsim on the plain copy: exit 1
  naming bacsim_truth.yaml; a folder no format detects: exit 1 naming it and the formats tried.
"""

import os
import shutil
import sys
import tempfile

from cli_util import check, finish, run, slurp, three_imu_scenario

SCENARIO = three_imu_scenario("{tracks: 1, aided_s: 10.0, open_loop_s: 10.0, calibration_s: 20.0, bac_window: 10}")
WINDOWS = ["--aided-s", "6", "--open-loop-s", "3"]


def plain_copy(sim_dir, out_dir):
    """The dataset as a real recording holds it: no simulator truth files."""
    shutil.copytree(sim_dir, out_dir)
    os.remove(os.path.join(out_dir, "mav0", "bacsim_truth.yaml"))


def check_evaluate(exe, work):
    base = ["evaluate", "sim/track_000", "--calibration", "sim/calibration", "--no-report"] + WINDOWS
    outs = {}
    for fmt in (None, "euroc", "bacsim"):
        out = "ev_" + (fmt or "auto")
        r = run(exe, base + ["--out", out] + ([] if fmt is None else ["--format", fmt]), work)
        check(r.returncode == 0, "evaluate --format %s: exit 0, got %d: %s" % (fmt, r.returncode, r.stderr[-600:]))
        outs[fmt] = out
    for name in ("tracks.csv", "summary.json"):
        ref = slurp(os.path.join(work, outs[None], name))
        check(isinstance(ref, bytes) and len(ref) > 0, "evaluate wrote %s" % name)
        for fmt in ("euroc", "bacsim"):
            check(slurp(os.path.join(work, outs[fmt], name)) == ref,
                  "evaluate --format %s: %s byte-identical to auto's" % (fmt, name))


def check_calibrate_fuse(exe, work):
    os.makedirs(os.path.join(work, "c"))
    r = run(exe, ["calibrate", "sim/calibration", "--out", "c/auto.yaml"], work)
    check(r.returncode == 0, "calibrate auto: exit 0: %s" % r.stderr[-600:])
    check(os.path.isfile(os.path.join(work, "c", "auto-camchain-imucam.yaml")),
          "calibrate auto on a simulated dataset: the simulator's path (camchain written)")
    r = run(exe, ["calibrate", "sim/calibration", "--out", "c/euroc.yaml", "--format", "euroc"], work)
    check(r.returncode == 0, "calibrate --format euroc: exit 0: %s" % r.stderr[-600:])
    check("no camchain: a recording has no camera model" in r.stdout
          and not os.path.exists(os.path.join(work, "c", "euroc-camchain-imucam.yaml")),
          "calibrate --format euroc: the recording path: %s" % r.stdout[-400:])
    fuse = ["fuse", "sim/track_000", "--calib", "c/auto.yaml"] + WINDOWS
    r = run(exe, fuse + ["--out", "f_auto"], work)
    check(r.returncode == 0 and "BAC axes" in r.stdout, "fuse auto: the dataset path: %d %s" % (r.returncode, r.stderr[-400:]))
    r = run(exe, fuse + ["--out", "f_euroc", "--format", "euroc"], work)
    check(r.returncode == 0 and "scored against ground truth" in r.stdout,
          "fuse --format euroc: evaluate's path: %d %s %s" % (r.returncode, r.stdout[-400:], r.stderr[-400:]))
    r = run(exe, ["fuse", "sim/track_000", "--calib", "c/auto.yaml", "--aided-s", "6", "--online", "--format", "euroc",
                  "--out", "f_online"], work)
    check(r.returncode == 0 and "clock offsets" in r.stdout
          and os.path.isfile(os.path.join(work, "f_online", "fused_online.csv")),
          "fuse --online --format euroc: the recording's stream: %d %s" % (r.returncode, r.stderr[-400:]))


def check_errors(exe, work):
    r = run(exe, ["evaluate", "sim/track_000", "--out", "x", "--format", "tum"], work)
    check(r.returncode == 2 and "error: --format: must be one of auto, bacsim, euroc, got 'tum'" in r.stderr,
          "--format tum: exit 2 listing the formats: %d %s" % (r.returncode, r.stderr.strip()))
    r = run(exe, ["calibrate", "plain", "--out", "c/x.yaml", "--format", "bacsim"], work)
    check(r.returncode == 1 and "bacsim_truth.yaml' is missing" in r.stderr,
          "--format bacsim on a plain recording: exit 1 naming the file: %d %s" % (r.returncode, r.stderr.strip()))
    os.makedirs(os.path.join(work, "empty", "cam0"))
    r = run(exe, ["evaluate", "empty", "--out", "x"] + WINDOWS, work)
    check(r.returncode == 1 and "empty: no recording format detects it" in r.stderr and "  euroc: " in r.stderr,
          "a folder no format detects: exit 1 naming it and the formats: %d %s" % (r.returncode, r.stderr.strip()))
    check(not os.path.exists(os.path.join(work, "x")), "nothing written for a refused recording")


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_cli_format_")
    try:
        with open(os.path.join(work, "t.yaml"), "w") as f:
            f.write(SCENARIO)
        r = run(exe, ["simulate", "t.yaml", "--out", "sim", "--calibration", "--seed", "4", "--tracks", "1"], work)
        check(r.returncode == 0, "simulate: exit 0: %s" % r.stderr.strip())
        plain_copy(os.path.join(work, "sim", "track_000"), os.path.join(work, "plain"))
        check_evaluate(exe, work)
        check_calibrate_fuse(exe, work)
        check_errors(exe, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
