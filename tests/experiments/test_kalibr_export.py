#!/usr/bin/env python3
"""Kalibr's reading rules (kalibr_rules.py) on every Kalibr-style file `bacsim simulate` writes, and
`bacsim export-kalibr` discovered as Kalibr's bag creator discovers a folder: imu*.csv streams and
cam*/<timestamp_ns>.png images, their numbers and stamps those of the dataset.

usage: test_kalibr_export.py BACSIM SCENARIO_DIR WORK_DIR
"""
import csv
import os
import shutil
import subprocess
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kalibr_rules  # noqa: E402

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL: " + what)


def run(args, expect=0):
    print("$ " + " ".join(args), flush=True)
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(p.stdout)
    if p.returncode != expect:
        sys.exit("exit %d (expected %d): %s" % (p.returncode, expect, " ".join(args)))
    return p.stdout


def euroc_rows(path):
    with open(path, newline="") as f:
        return [r for r in csv.reader(f) if r and not r[0].startswith("#")]


def main():
    bacsim, scenarios, work = (os.path.abspath(a) for a in sys.argv[1:4])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scenario = os.path.join(work, "short.yaml")
    with open(scenario, "w") as f:
        f.write("base: %s\nname: kalibr-export\nprotocol: {aided_s: 1.0, open_loop_s: 0.5}\n"
                % os.path.join(scenarios, "white.yaml"))
    sim = os.path.join(work, "sim")
    run([bacsim, "simulate", scenario, "--out", sim, "--tracks", "1", "--frames", "--quiet"])
    track = os.path.join(sim, "track_000")

    # Reading rules on simulate's Kalibr files.
    for bad in (kalibr_rules.check_camchain(os.path.join(track, "truth-camchain-imucam.yaml")),
                kalibr_rules.check_imu_files(os.path.join(track, "truth-imu.yaml"), 3)):
        for b in bad:
            check(False, b)

    out = os.path.join(work, "kalibr")
    run([bacsim, "export-kalibr", track, "--out", out])
    streams, bad = kalibr_rules.discover_bag_folder(out)
    for b in bad:
        check(False, b)
    check(sorted(streams) == ["/cam0/image_raw", "/imu0", "/imu1", "/imu2"], "bag topics: %s" % sorted(streams))
    for i in range(3):
        src = euroc_rows(os.path.join(track, "mav0", "imu%d" % i, "data.csv"))
        with open(os.path.join(out, "imu%d.csv" % i), newline="") as f:
            rows = list(csv.reader(f))
        check(rows[0] == ["timestamp", "omega_x", "omega_y", "omega_z", "alpha_x", "alpha_y", "alpha_z"],
              "imu%d.csv header: %s" % (i, rows[0]))
        check(len(rows) - 1 == len(src) > 100, "imu%d.csv: every sample (%d of %d)" % (i, len(rows) - 1, len(src)))
        same = all(int(a[0]) == int(b[0]) and all(float(x) == float(y) for x, y in zip(a[1:], b[1:]))
                   for a, b in zip(rows[1:], src))
        check(same, "imu%d.csv: the dataset's stamps and numbers, bit for bit" % i)
        for b in kalibr_rules.check_imu_input(os.path.join(out, "imu%d.yaml" % i), i):
            check(False, b)
    cam = streams.get("/cam0/image_raw", [])
    frames = [int(r[0]) for r in euroc_rows(os.path.join(track, "mav0", "cam0", "data.csv"))]
    check(cam == frames and len(cam) >= 30, "cam0/: one PNG per frame of cam0/data.csv (%d of %d)" % (len(cam), len(frames)))
    imu = streams.get("/imu0", [0])
    # Camera stamps on the camera clock: within the IMU's span give or take the 0.1 s a time
    # offset may reach.
    check(cam and imu[0] - 1e8 <= cam[0] and cam[-1] <= imu[-1] + 1e8,
          "cam0 stamps %d..%d within the IMU's %d..%d" % (cam[0], cam[-1], imu[0], imu[-1]) if cam else "no frames")

    # Bad input: an IMU without accelerometer columns is refused, naming its file; a used --out too.
    broken = os.path.join(work, "gyro_only")
    shutil.copytree(os.path.join(track, "mav0", "imu0"), os.path.join(broken, "mav0", "imu0"))
    data = os.path.join(broken, "mav0", "imu0", "data.csv")
    with open(data) as f:
        lines = f.read().splitlines()
    with open(data, "w") as f:
        f.write("\n".join(",".join(l.split(",")[:4]) for l in lines) + "\n")
    msg = run([bacsim, "export-kalibr", broken, "--out", os.path.join(work, "k2")], expect=1)
    check(data in msg and "accelerometer" in msg, "4-column IMU refused naming " + data)
    check(not os.path.exists(os.path.join(work, "k2", "imu0.csv")), "nothing written for a refused dataset")
    msg = run([bacsim, "export-kalibr", track, "--out", out], expect=1)
    check("--out" in msg, "a non-empty --out refused")

    if FAILURES:
        sys.exit("%d check(s) failed" % len(FAILURES))
    print("all checks passed")


if __name__ == "__main__":
    main()
