#!/usr/bin/env python3
"""CTest check of `bacsim fuse --online` through the command line:

    test_cli_online.py BACSIM_EXE

A simulated three-IMU dataset (synthetic camera) and its stage-A calibration:
- fuse --online on the dataset (bac_online, kf_virtual_gyro, median_axes): exit 0, the throughput
  line, fused_online.csv with one row per IMU sample of mav0/imu0/data.csv in time order, phases
  unreferenced* aided+ open_loop+ split at --aided-s, the aided error against the simulator truth
  at the camera's level (0.75-2.5 mrad RMS; the camera's is 1.5), the open-loop error growing for
  the estimators with the calibration's fixed biases and smaller for kf_virtual_gyro, which tracks
  them; the TUM file one line per referenced row;
- the same dataset as a plain recording whose only orientation source is its ground truth on its
  own clock (250 ms late): the clock printed, the aided error near zero (reset to the truth),
  errors written;
- the self-check (spans of the aided part, the open loop) passes on both, printed on stdout; the
  recording with its ground truth's clock declared 0 in its sensor.yaml (so 250 ms off) fails it:
  exit 3 naming the spans and the clock, exit 0 with --accept-suspect and the same files;
- usage errors exit 2 and write nothing: an affine or unknown --method (listing the streaming
  estimators), --method without --online, --online with a batch-only option, no --calib."""

import csv
import math
import os
import shutil
import sys
import tempfile

from cli_util import check, finish, run, three_imu_scenario

SCENARIO = three_imu_scenario("{tracks: 1, aided_s: 6.0, open_loop_s: 6.0, calibration_s: 20.0, bac_window: 10}")
GT_SHIFT_NS = 250000000  # the ground truth's clock: 0.25 s late on imu0's
AIDED_S = 6.0
STREAMING = "bac_online, kf_virtual_gyro, median_axes"


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def data_rows(path):
    with open(path) as f:
        return sum(1 for line in f if line.strip() and not line.startswith("#"))


def phases_in_order(rows):
    """unreferenced* aided+ open_loop+, times increasing."""
    order = {"unreferenced": 0, "aided": 1, "open_loop": 2}
    ranks = [order.get(r["phase"], -1) for r in rows]
    times = [float(r["time_s"]) for r in rows]
    return (-1 not in ranks and ranks == sorted(ranks) and 1 in ranks and 2 in ranks
            and all(b > a for a, b in zip(times, times[1:])))


def error_summary(rows):
    aided = [float(r["error_rad"]) for r in rows if r["phase"] == "aided"]
    opened = [(float(r["time_s"]), float(r["error_rad"])) for r in rows if r["phase"] == "open_loop"]
    rms = math.sqrt(sum(e * e for e in aided) / len(aided))
    return rms, opened


def make_plain(sim_dir, out_dir):
    """The dataset as a recording holds it: no simulator files, no camera reference, the ground
    truth (then the only orientation source) stamped GT_SHIFT_NS late."""
    shutil.copytree(sim_dir, out_dir)
    mav0 = os.path.join(out_dir, "mav0")
    os.remove(os.path.join(mav0, "bacsim_truth.yaml"))
    shutil.rmtree(os.path.join(mav0, "attitude0"))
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


def self_check_line(stdout):
    """(median residual ratio, open-loop ratio) from the self-check line, or None."""
    for line in stdout.splitlines():
        if line.startswith("self-check: "):
            words = line.split()
            try:
                return float(words[words.index("residual") + 1]), float(words[words.index("bound") - 3])
            except (ValueError, IndexError):
                return None
    return None


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_cli_online_")
    try:
        with open(os.path.join(work, "t.yaml"), "w") as f:
            f.write(SCENARIO)
        r = run(exe, ["simulate", "t.yaml", "--out", "sim", "--calibration", "--seed", "4", "--tracks", "1",
                      "--quiet"], work)
        check(r.returncode == 0, "simulate: exit 0: %s" % r.stderr.strip())
        r = run(exe, ["calibrate", os.path.join("sim", "calibration"), "--out", "cal.yaml"], work)
        check(r.returncode == 0, "calibrate: exit 0: %s" % r.stderr.strip())
        ds = os.path.join("sim", "track_000")
        n_imu = data_rows(os.path.join(work, ds, "mav0", "imu0", "data.csv"))

        first = None
        at5 = {}
        for method in ("bac_online", "kf_virtual_gyro", "median_axes"):
            out = "on_" + method
            r = run(exe, ["fuse", ds, "--calib", "cal.yaml", "--out", out, "--online", "--method", method,
                          "--aided-s", str(AIDED_S)], work)
            check(r.returncode == 0, "%s: exit 0, got %d: %s" % (method, r.returncode, r.stderr.strip()))
            check(("through %s in" % method) in r.stdout and "samples/s" in r.stdout,
                  "%s: the throughput line: %s" % (method, r.stdout.strip()))
            sc = self_check_line(r.stdout)
            check(sc is not None and sc[0] < 3.0 and sc[1] < 1.0,
                  "%s: the self-check passes (residual < 3 sigma, open loop < its bound): %s" % (method, sc))
            rows = read_rows(os.path.join(work, out, "fused_online.csv"))
            check(len(rows) == n_imu, "%s: one row per IMU sample: %d rows, %d samples" % (method, len(rows), n_imu))
            check(phases_in_order(rows), "%s: phases unreferenced* aided+ open_loop+ in time order" % method)
            t0 = float(rows[0]["time_s"])
            late = [r_ for r_ in rows if r_["phase"] != "open_loop" and float(r_["time_s"]) > t0 + AIDED_S + 1e-9]
            check(not late, "%s: no aided row after --aided-s" % method)
            rms, opened = error_summary(rows)
            # The synthetic camera's 0.05 deg per axis is 1.5 mrad RMS of angle; between frames the gyros
            # add little.
            check(0.75e-3 < rms < 2.5e-3, "%s: aided RMS error %.3g mrad in 0.75..2.5 mrad (the camera's 1.5)"
                  % (method, rms * 1e3))
            t_open = opened[0][0]
            at = {h: next((e for t, e in opened if t >= t_open + h), None) for h in (0.5, 5.0)}
            at5[method] = at[5.0]
            check(at[5.0] is not None and at[5.0] < 0.02, "%s: open-loop error at 5 s below 20 mrad: %s" % (method, at))
            if method != "kf_virtual_gyro" and at[5.0] is not None:
                # Fixed biases (the calibration track's): the open loop drifts (measured 5.1, 5.5 mrad at 5 s).
                check(at[5.0] > at[0.5] + 1e-3, "%s: the open-loop error grows by > 1 mrad from 0.5 to 5 s: %s"
                      % (method, at))
            with open(os.path.join(work, out, "fused_online.tum")) as f:
                tum = [l.split() for l in f if not l.startswith("#")]
            referenced = sum(1 for r_ in rows if r_["phase"] != "unreferenced")
            check(len(tum) == referenced and all(len(l) == 8 for l in tum),
                  "%s: the TUM file has %d lines of 8 fields, want %d" % (method, len(tum), referenced))
            if method == "bac_online":
                with open(os.path.join(work, out, "fused_online.csv"), "rb") as f:
                    first = f.read()
        # kf_virtual_gyro tracks the biases while aided: its open loop drifts less than bac_online's
        # with the calibration track's biases (measured 0.47 against 5.1 mrad at 5 s).
        check(None not in at5.values() and at5["kf_virtual_gyro"] < 0.5 * at5["bac_online"],
              "kf_virtual_gyro's open-loop error at 5 s below half bac_online's: %s" % at5)
        # The default method is bac_online, and the same command gives the same bytes.
        r = run(exe, ["fuse", ds, "--calib", "cal.yaml", "--out", "on_default", "--online", "--aided-s", str(AIDED_S)],
                work)
        check(r.returncode == 0, "default --method: exit 0: %s" % r.stderr.strip())
        if r.returncode == 0:
            with open(os.path.join(work, "on_default", "fused_online.csv"), "rb") as f:
                check(first is not None and f.read() == first, "the default --method is bac_online, byte for byte")

        # A plain recording whose only orientation source is its ground truth, on its own clock.
        make_plain(os.path.join(work, ds), os.path.join(work, "rec"))
        r = run(exe, ["fuse", "rec", "--calib", "cal.yaml", "--out", "on_rec", "--online", "--aided-s", str(AIDED_S)],
                work)
        check(r.returncode == 0, "recording: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        gt_line = [l for l in r.stdout.splitlines() if l.startswith("  ground_truth: ") or l.startswith("  reference: ")]
        check(gt_line and abs(float(gt_line[0].split()[1]) - 250.0) < 0.5,
              "recording: the ground truth's clock (250 ms) printed: %s" % r.stdout[:800])
        rows = read_rows(os.path.join(work, "on_rec", "fused_online.csv"))
        check(rows and "error_rad" in rows[0], "recording: errors against its ground truth written")
        if rows and "error_rad" in rows[0]:
            check(phases_in_order(rows), "recording: phases in order")
            rms, opened = error_summary(rows)
            check(rms < 5e-4, "recording: aided RMS %.3g mrad below 0.5 mrad (reset to the truth)" % (rms * 1e3))
            check(opened[-1][1] > 5 * rms, "recording: the open loop drifts past 5x the aided RMS")
        sc = self_check_line(r.stdout)
        check(sc is not None and sc[0] < 3.0 and sc[1] < 1.0, "recording: the self-check passes: %s" % (sc,))

        # The ground truth's clock declared 0 in its sensor.yaml: it is 250 ms off, and the self-check says so.
        shutil.copytree(os.path.join(work, "rec"), os.path.join(work, "rec_bad"))
        with open(os.path.join(work, "rec_bad", "mav0", "state_groundtruth_estimate0", "sensor.yaml"), "a") as f:
            f.write("\ntime_offset_s: 0.0\n")
        for extra, code in (([], 3), (["--accept-suspect"], 0)):
            out = "on_bad%d" % code
            r = run(exe, ["fuse", "rec_bad", "--calib", "cal.yaml", "--out", out, "--online", "--aided-s",
                          str(AIDED_S)] + extra, work)
            check(r.returncode == code, "wrong declared clock %s: exit %d, got %d: %s"
                  % (extra, code, r.returncode, r.stderr.strip()[-600:]))
            check("the self-check finds these results cannot be right" in r.stderr
                  and "the gyros do not follow the reference" in r.stderr and "clock offset" in r.stderr,
                  "wrong declared clock %s: the self-check's reason on stderr: %s" % (extra, r.stderr.strip()[-600:]))
            sc = self_check_line(r.stdout)
            check(sc is not None and sc[0] > 10.0, "wrong declared clock: residual above the limit 10: %s" % (sc,))
            check(os.path.exists(os.path.join(work, out, "fused_online.csv")),
                  "wrong declared clock %s: the files are still written" % extra)

        # Usage errors: exit 2, named, nothing written.
        base = ["fuse", ds, "--calib", "cal.yaml", "--out", "bad"]
        for args, want in [
            (["--online", "--method", "bac"], "--method: must be one of " + STREAMING + " (the streaming estimators), "
             "got 'bac': an affine method, fixed at the end of the aided part"),
            (["--online", "--method", "ave"], "got 'ave': an affine method"),
            (["--online", "--method", "kalman"], "--method: must be one of " + STREAMING + " (the streaming "
             "estimators), got 'kalman'"),
            (["--method", "median_axes"], "--online"),
            (["--online", "--bac2", "0,1"], "--bac2"),
            (["--online", "--open-loop-s", "3"], "--open-loop-s"),
        ]:
            r = run(exe, base + args, work)
            check(r.returncode == 2 and want in r.stderr, "%s: exit 2 naming %r, got %d: %s"
                  % (" ".join(args), want, r.returncode, r.stderr.strip()))
        r = run(exe, ["fuse", ds, "--out", "bad", "--online"], work)
        check(r.returncode == 2 and "--calib" in r.stderr, "no --calib: exit 2, got %d: %s"
              % (r.returncode, r.stderr.strip()))
        r = run(exe, ["fuse", ds, "--calib", "missing.yaml", "--out", "bad", "--online"], work)
        check(r.returncode == 2 and "missing.yaml" in r.stderr, "a missing --calib file: exit 2 naming it, got %d: %s"
              % (r.returncode, r.stderr.strip()))
        check(not os.path.exists(os.path.join(work, "bad")), "nothing written by refused commands")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    sys.exit(main(os.path.abspath(sys.argv[1])))
