#!/usr/bin/env python3
"""An independent reader of `bacsim simulate` / `bacsim calibrate` output, written from the public
descriptions of the EuRoC/ASL dataset layout, the TUM trajectory format and Kalibr's IMU and
camera-IMU yaml files, not from bacsim's writer. It simulates a short rendered scenario, calibrates
it, runs fuse on it, and checks that the files load the way those tools load them.

usage: test_export_formats.py BACSIM SCENARIO_DIR WORK_DIR
"""
import csv
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import yaml

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kalibr_rules  # noqa: E402

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL: " + what)


def run(args):
    print("$ " + " ".join(args), flush=True)
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(p.stdout)
    if p.returncode != 0:
        sys.exit("command failed (%d): %s" % (p.returncode, " ".join(args)))
    return p.stdout


def rows(path):
    """EuRoC csv: a '#' header line, then comma separated rows."""
    with open(path, newline="") as f:
        lines = list(csv.reader(f))
    return lines[0], [r for r in lines[1:] if r and not r[0].startswith("#")]


def transform(node):
    """EuRoC's T_BS: {cols: 4, rows: 4, data: [16 numbers, row-major]}."""
    assert node["rows"] == 4 and node["cols"] == 4
    return np.array(node["data"], dtype=float).reshape(4, 4)


def check_rotation(T, what):
    R = T[:3, :3]
    check(np.abs(R.T @ R - np.eye(3)).max() < 1e-9, what + ": rotation orthonormal")
    check(abs(np.linalg.det(R) - 1.0) < 1e-9, what + ": det +1")
    check(np.allclose(T[3], [0, 0, 0, 1]), what + ": last row 0 0 0 1")


def check_stamps(ts, what):
    check(all(len(str(t)) == 19 for t in ts), what + ": 19-digit absolute ns stamps")
    check(all(t >= 10**9 for t in ts), what + ": stamps of at least 1 s")
    check(all(b > a for a, b in zip(ts, ts[1:])), what + ": stamps strictly ascending")


def check_kalibr_imu(path, n):
    """Kalibr's imu yaml: top-level imu0..imu<n-1> (0-based) with the keys its reader requires."""
    with open(path) as f:
        k = yaml.safe_load(f)
    check(sorted(k) == ["imu%d" % i for i in range(n)], path + ": keys imu0..imu%d" % (n - 1))
    for i in range(n):
        m = k["imu%d" % i]
        for key in ("rostopic", "update_rate", "accelerometer_noise_density", "accelerometer_random_walk",
                    "gyroscope_noise_density", "gyroscope_random_walk"):
            check(key in m, "%s: imu%d has %s" % (path, i, key))
        if i > 0:
            check("T_i_b" in m and "time_offset" in m, "%s: imu%d has T_i_b and time_offset" % (path, i))
        check(m["update_rate"] > 0 and m["gyroscope_noise_density"] > 0, "%s: imu%d rates and densities > 0" % (path, i))
    return k


def check_dataset(root, n_expected):
    mav0 = os.path.join(root, "mav0")
    imus = sorted(d for d in os.listdir(mav0) if d.startswith("imu"))
    check(imus == ["imu%d" % i for i in range(n_expected)], root + ": imu0.. folders, 0-based")
    with open(os.path.join(mav0, "bacsim_truth.yaml")) as f:
        truth = yaml.safe_load(f)
    T_bs = []
    for i, name in enumerate(imus):
        header, data = rows(os.path.join(mav0, name, "data.csv"))
        check(header[0].startswith("#timestamp") and len(header) == 7, name + ": 7-column header")
        check(header[1].startswith("w_RS_S_x") and header[4].startswith("a_RS_S_x"), name + ": gyro then accelerometer")
        check(all(len(r) == 7 for r in data), name + ": every row has 7 columns")
        ts = [int(r[0]) for r in data]
        check_stamps(ts, name)
        w = np.array([[float(x) for x in r[1:4]] for r in data])
        a = np.array([[float(x) for x in r[4:7]] for r in data])
        # Hand-held motion: rates of a few rad/s at most, specific force about 1 g on average.
        check(np.abs(w).max() < 20.0, name + ": gyro columns in rad/s")
        g = np.linalg.norm(a, axis=1).mean()
        check(abs(g - 9.81) < 1.5, name + ": accelerometer columns in m/s^2 (mean |a| %.2f)" % g)
        with open(os.path.join(mav0, name, "sensor.yaml")) as f:
            s = yaml.safe_load(f)
        check(s["sensor_type"] == "imu", name + ": sensor_type imu")
        T = transform(s["T_BS"])
        check_rotation(T, name + " T_BS")
        R_true = np.array(truth["imus"][i]["R_m_i"], dtype=float).reshape(3, 3)
        check(np.abs(T[:3, :3] - R_true).max() < 1e-12, name + ": T_BS is the true mounting")
        dt = np.median(np.diff(ts)) * 1e-9
        check(abs(1.0 / dt - s["rate_hz"]) < 1e-3 * s["rate_hz"], name + ": rate_hz matches the stamps")
        for key in ("gyroscope_noise_density", "gyroscope_random_walk", "accelerometer_noise_density",
                    "accelerometer_random_walk"):
            check(key in s, name + ": sensor.yaml has " + key)
        T_bs.append(T)
    with open(os.path.join(mav0, "cam0", "sensor.yaml")) as f:
        cam = yaml.safe_load(f)
    check(cam["sensor_type"] == "camera" and cam["camera_model"] == "pinhole", "cam0: pinhole camera")
    check(len(cam["intrinsics"]) == 4 and len(cam["resolution"]) == 2, "cam0: intrinsics and resolution")
    T_cam = transform(cam["T_BS"])
    header, frames = rows(os.path.join(mav0, "cam0", "data.csv"))
    check(header == ["#timestamp [ns]", "filename"], "cam0: header")
    check_stamps([int(r[0]) for r in frames], "cam0")
    check(all(r[1] == r[0] + ".png" for r in frames), "cam0: <timestamp>.png")
    header, att = rows(os.path.join(mav0, "attitude0", "data.csv"))
    check(header[1] == "q_RS_w []" and len(header) == 11, "attitude0: q_w first, 6 covariance columns")
    check_stamps([int(r[0]) for r in att], "attitude0")
    for r in att:
        q = np.array([float(x) for x in r[1:5]])
        xx, xy, xz, yy, yz, zz = (float(x) for x in r[5:11])
        S = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        if abs(np.linalg.norm(q) - 1) > 1e-9 or np.linalg.eigvalsh(S).min() <= 0:
            check(False, "attitude0: unit quaternion and positive definite covariance at " + r[0])
            break
    header, gt = rows(os.path.join(mav0, "state_groundtruth_estimate0", "data.csv"))
    check(len(header) == 17 and header[4].startswith("q_RS_w"), "groundtruth: 17 EuRoC columns, q_w first")
    check_stamps([int(r[0]) for r in gt], "groundtruth")
    # TUM: "t x y z qx qy qz qw", seconds, quaternion w last.
    for tum in ("groundtruth.tum", "attitude0.tum"):
        with open(os.path.join(root, tum)) as f:
            lines = [l.split() for l in f if l.strip() and not l.startswith("#")]
        t = [float(l[0]) for l in lines]
        check(all(len(l) == 8 for l in lines), tum + ": 8 fields")
        check(all(b > a for a, b in zip(t, t[1:])) and t[0] > 1e9, tum + ": absolute ascending seconds")
        check(all(abs(math.sqrt(sum(float(x) ** 2 for x in l[4:8])) - 1) < 1e-9 for l in lines), tum + ": unit quaternions")
    return truth, T_bs, T_cam


def check_kalibr_against(imu_path, chain_path, C, b, T_bs, T_cam, time_offset_s):
    k = check_kalibr_imu(imu_path, len(C))
    # Kalibr's own reading rules (types, keys, list sizes) on the results file, the per-IMU input
    # files beside it and the camchain.
    for bad in kalibr_rules.check_imu_files(imu_path, len(C)) + kalibr_rules.check_camchain(chain_path):
        check(False, bad)
    for i in range(len(C)):
        m = k["imu%d" % i]
        M = np.array(m["gyroscopes"]["M"], dtype=float)
        check(np.abs(M - np.linalg.inv(C[i])).max() < 1e-12, "%s: imu%d M = C^-1" % (imu_path, i))
        check(np.abs(np.array(m["gyroscopes"]["bias"]) - np.linalg.inv(C[i]) @ b[i]).max() < 1e-15,
              "%s: imu%d bias = C^-1 b" % (imu_path, i))
        if i > 0:
            T_i_b = np.array(m["T_i_b"], dtype=float)
            check(np.abs(T_i_b - np.linalg.inv(T_bs[i]) @ T_bs[0]).max() < 1e-12,
                  "%s: imu%d T_i_b maps imu0 into imu%d" % (imu_path, i, i))
    with open(chain_path) as f:
        chain = yaml.safe_load(f)
    c = chain["cam0"]
    T_cam_imu = np.array(c["T_cam_imu"], dtype=float)
    check(np.abs(T_cam_imu - np.linalg.inv(T_cam) @ T_bs[0]).max() < 1e-12, chain_path + ": T_cam_imu imu0 into cam0")
    check(abs(c["timeshift_cam_imu"] + time_offset_s) < 1e-15, chain_path + ": timeshift_cam_imu = -(t_cam - t_imu)")
    for key in ("camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution", "rostopic"):
        check(key in c, chain_path + ": cam0 has " + key)


def main():
    bacsim, scenarios, work = (os.path.abspath(a) for a in sys.argv[1:4])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scenario = os.path.join(work, "export.yaml")
    with open(scenario, "w") as f:
        f.write("base: %s\nname: export-check\nprotocol: {calibration_s: 12, aided_s: 3, open_loop_s: 1}\n"
                % os.path.join(scenarios, "white.yaml"))
    sim = os.path.join(work, "sim")
    run([bacsim, "simulate", scenario, "--out", sim, "--tracks", "1", "--calibration"])
    calib = os.path.join(work, "calib.yaml")
    out = run([bacsim, "calibrate", os.path.join(sim, "calibration"), "--out", calib])
    check("with their own covariance" in out, "calibrate uses the references' own covariance")
    run([bacsim, "fuse", os.path.join(sim, "track_000"), "--calib", calib, "--out", os.path.join(work, "fuse"),
         "--aided-s", "2.5", "--open-loop-s", "0.5"])

    for root in (os.path.join(sim, "calibration"), os.path.join(sim, "track_000")):
        truth, T_bs, T_cam = check_dataset(root, 3)
        n = len(truth["imus"])
        C = [np.array(m["C"], dtype=float).reshape(3, 3) for m in truth["imus"]]
        # The true biases at the first sample, from the simulator's truth.
        b = []
        for i in range(n):
            _, tr = rows(os.path.join(root, "mav0", "imu%d" % i, "truth.csv"))
            b.append(np.array([float(x) for x in tr[0][7:10]]))
        check_kalibr_against(os.path.join(root, "truth-imu.yaml"), os.path.join(root, "truth-camchain-imucam.yaml"),
                             C, b, T_bs, T_cam, truth["cam0"]["time_offset_s"])

    # The estimated calibration: our file, its bias CSV and Kalibr's view of it.
    with open(calib) as f:
        ours = yaml.safe_load(f)
    n = ours["imu_count"]
    C = [np.array(ours["imu%d" % i]["C"], dtype=float) for i in range(n)]
    check(ours["bias_file"] == "calib-bias.csv" and "bias" not in ours["imu0"], "calib.yaml: biases in a CSV")
    header, bias_rows = rows(os.path.join(work, ours["bias_file"]))
    check(header[0] == "#imu" and len(header) == 6, "bias CSV header")
    last = {}
    for r in bias_rows:
        last[r[0]] = np.array([float(x) for x in r[3:6]])
    b = [last["imu%d" % i] for i in range(n)]
    _, T_bs, T_cam = check_dataset(os.path.join(sim, "calibration"), n)
    with open(os.path.join(sim, "calibration", "mav0", "bacsim_truth.yaml")) as f:
        offset = yaml.safe_load(f)["cam0"]["time_offset_s"]
    # Kalibr's transforms of the estimate: the estimated mountings at the positions of T_BS.
    T_est = []
    for i in range(n):
        T = T_bs[i].copy()
        T[:3, :3] = np.array(ours["imu%d" % i]["R_m_i"], dtype=float)
        T_est.append(T)
    check_kalibr_against(os.path.join(work, "calib-imu.yaml"), os.path.join(work, "calib-camchain-imucam.yaml"),
                         C, b, T_est, T_cam, offset)
    # Stage A recovered the mountings within 0.05 deg of the truth (T_BS).
    for i in range(n):
        R = np.array(ours["imu%d" % i]["R_m_i"], dtype=float)
        err = math.degrees(math.acos(min(1.0, (np.trace(R.T @ T_bs[i][:3, :3]) - 1) / 2)))
        check(err < 0.05, "imu%d: R_m_i within 0.05 deg of T_BS (%.4f deg)" % (i, err))

    if FAILURES:
        sys.exit("%d check(s) failed" % len(FAILURES))
    print("all checks passed")


if __name__ == "__main__":
    main()
