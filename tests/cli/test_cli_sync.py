#!/usr/bin/env python3
"""CTest check of `bacsim sync` on the reference layouts and a wrapped clock:

    test_cli_sync.py BACSIM_EXE

One gyro log and one orientation trajectory of the same motion (reference clock 0.3 s ahead)
are written as attitude0/data.csv (5 columns), a TUM file (seconds, w last), EuRoC's 17-column
ground truth and its 8-column prefix; `sync --reference` must find the same offset from each (a
file, a source folder, its data.csv). Then the gyro log again as a seconds file of a 32-bit
microsecond counter that wraps inside it: the offset comes out and the wrap is warned about."""

import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

failures = []

EPOCH_NS = 1700000000000000000
OFFSET_S = 0.3  # t_ref = t_gyro + OFFSET_S
DURATION_S = 30.0
GYRO_HZ = 200.0
REF_HZ = 50.0
WRAP_US = 2 ** 32


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def body_rate(t):
    return (1.1 * math.sin(2.1 * t) + 0.6 * math.sin(5.3 * t + 0.4) + 0.3 * math.sin(11.7 * t),
            0.9 * math.sin(1.7 * t + 1.0) + 0.5 * math.sin(7.1 * t + 2.0),
            0.8 * math.sin(3.1 * t + 0.3) + 0.4 * math.sin(9.3 * t + 1.2) + 0.2 * math.sin(0.7 * t))


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def trajectory():
    """(t [s] on the body's clock, q_w, q_x, q_y, q_z) at REF_HZ, integrated from body_rate."""
    out = []
    q = (1.0, 0.0, 0.0, 0.0)
    dt = 1e-4
    every = int(round(1.0 / REF_HZ / dt))
    k = 0
    while k * dt < DURATION_S:
        if k % every == 0:
            out.append((k * dt, q))
        w = body_rate((k + 0.5) * dt)
        a = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2) * dt
        s = math.sin(0.5 * a) / (a / dt) if a > 0 else 0.5 * dt
        q = qmul(q, (math.cos(0.5 * a), w[0] * s, w[1] * s, w[2] * s))
        n = math.sqrt(sum(c * c for c in q))
        q = tuple(c / n for c in q)
        k += 1
    return out


def seconds(ns):
    return "%d.%09d" % (ns // 1000000000, ns % 1000000000)


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def sync(exe, a, b, reference=True):
    r = subprocess.run([exe, "sync", a, b] + (["--reference"] if reference else []), capture_output=True,
                       text=True, timeout=300)
    name = "sync %s %s" % (os.path.basename(a), b)
    check(r.returncode == 0, "%s: exit status %d; stderr: %s" % (name, r.returncode, r.stderr.strip()))
    m = re.search(r"offset = (\S+) s", r.stdout)
    check(m is not None, "%s: no offset in the output: %s" % (name, r.stdout))
    return (float(m.group(1)) if m else float("nan")), r


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_cli_sync_")
    try:
        # The gyro, on its own clock (integer ns).
        n_gyro = int(DURATION_S * GYRO_HZ)
        gyro_rows = []
        for k in range(n_gyro):
            t = k / GYRO_HZ
            gyro_rows.append((EPOCH_NS + round(t * 1e9), body_rate(t)))
        gyro = os.path.join(work, "gyro.csv")
        write(gyro, "#timestamp [ns],w_x [rad s^-1],w_y [rad s^-1],w_z [rad s^-1]\n" +
              "".join("%d,%r,%r,%r\n" % (ns, w[0], w[1], w[2]) for ns, w in gyro_rows))

        # One trajectory, every layout.
        traj = [(EPOCH_NS + round((t + OFFSET_S) * 1e9), q) for t, q in trajectory()]
        pos = lambda ns: (0.1 * math.sin((ns - EPOCH_NS) * 1e-9), 0.2, -0.05 * (ns - EPOCH_NS) * 1e-9)
        mav0 = os.path.join(work, "rec", "mav0")
        attitude = os.path.join(mav0, "attitude0", "data.csv")
        write(attitude, "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n" +
              "".join("%d,%r,%r,%r,%r\n" % ((ns,) + q) for ns, q in traj))
        write(os.path.join(mav0, "attitude0", "sensor.yaml"), "rate_hz: %g\nsigma_rad: 0.0003\n" % REF_HZ)
        tum = os.path.join(work, "reference.tum")
        write(tum, "# t x y z qx qy qz qw\n" +
              "".join("%s %r %r %r %r %r %r %r\n" % ((seconds(ns),) + pos(ns) + (q[1], q[2], q[3], q[0]))
                      for ns, q in traj))
        gt_dir = os.path.join(mav0, "state_groundtruth_estimate0")
        gt = os.path.join(gt_dir, "data.csv")
        write(gt, "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
                  "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
                  "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                  "b_a_RS_S_z [m s^-2]\n" +
              "".join("%d,%r,%r,%r,%r,%r,%r,%r,0,0,0,0.001,0.002,-0.001,0.01,0.02,0.03\n" % ((ns,) + pos(ns) + q)
                      for ns, q in traj))
        gt8 = os.path.join(work, "gt8.csv")
        write(gt8, "".join("%d,%r,%r,%r,%r,%r,%r,%r\n" % ((ns,) + pos(ns) + q) for ns, q in traj))

        base, r = sync(exe, gyro, attitude)
        check(abs(base - OFFSET_S) < 1e-3, "attitude0: offset %r, expected %r" % (base, OFFSET_S))
        check("B (attitude layout): " in r.stdout, "attitude0: layout named: %s" % r.stdout)
        for b, layout in [(tum, "tum"), (gt, "euroc_groundtruth"), (gt_dir, "euroc_groundtruth"),
                          (os.path.join(mav0, "attitude0"), "attitude"), (gt8, "pose")]:
            off, r = sync(exe, gyro, b)
            check(abs(off - base) < 1e-6, "%s: offset %r, the attitude0 form gives %r" % (b, off, base))
            check("B (%s layout): " % layout in r.stdout, "%s: layout %s named: %s" % (b, layout, r.stdout))
            check(r.stderr.strip() == "", "%s: no warning: %s" % (b, r.stderr.strip()))

        # The gyro as a seconds log of a 32-bit us counter that wraps 2 s after the start; its
        # clock: t_wrapped = t_gyro - (EPOCH - start) after unwrapping.
        start_us = WRAP_US - 2000000
        wrapped = os.path.join(work, "wrapped.csv")
        lines = ["time [s],w_x,w_y,w_z\n"]
        for k, (ns, w) in enumerate(gyro_rows):
            us = (start_us + round(k / GYRO_HZ * 1e6)) % WRAP_US
            lines.append("%d.%06d,%r,%r,%r\n" % (us // 1000000, us % 1000000, w[0], w[1], w[2]))
        write(wrapped, "".join(lines))
        off, r = sync(exe, gyro, wrapped, reference=False)
        want = EPOCH_NS * 1e-9 - start_us * 1e-6  # t_gyro = t_wrapped + offset
        check(abs(off - want) < 1e-4, "wrapped: offset %r, expected %r" % (off, want))
        check("bacsim: warning: " + wrapped + ":402: the clock wrapped (a 32-bit microsecond counter, "
              "4294.967296 s); unwrapped" in r.stderr, "wrapped: the warning names the row: %s" % r.stderr.strip())
        check("the clock wrapped once (unwrapped), no gap" in r.stdout, "wrapped: counted: %s" % r.stdout)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if failures:
        print("%d failure(s)" % len(failures))
        return 1
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
