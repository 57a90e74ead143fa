#!/usr/bin/env python3
"""CTest check of the bacsim command line on bad input:

    test_cli_errors.py BACSIM_EXE

Each case runs the real CLI and checks the exit status (2 for usage errors, 1 for bad input
files, 3 for a suspect stage A without --accept-suspect), that the message on stderr names the
subcommand, the option or file:line:key and what was expected, and that nothing was written; and
that `--truth-cache off` writes no DIR/truth and changes no byte of the results."""

import glob
import json
import os
import shutil
import resource
import signal
import stat
import subprocess
import sys
import tempfile

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def run(exe, args, timeout=300, max_file_bytes=None):
    def limit():  # a full disk without root or a tmpfs: files beyond the limit fail with EFBIG
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (max_file_bytes, resource.RLIM_INFINITY))
    try:
        return subprocess.run([exe] + args, capture_output=True, text=True, errors="replace", timeout=timeout,
                              preexec_fn=limit if max_file_bytes else None)
    except subprocess.TimeoutExpired:  # a hang (a FIFO read or written) fails the check, not CI
        return subprocess.CompletedProcess([exe] + args, -999, "", "TIMEOUT after %d s (hung)" % timeout)


def expect(exe, args, code, parts, absent=(), timeout=300):
    r = run(exe, args, timeout)
    name = " ".join(args)
    check(r.returncode == code, "%s: exit status %d, expected %d; stderr: %s"
          % (name, r.returncode, code, r.stderr.strip()))
    for p in parts:
        check(p in r.stderr, "%s: stderr contains %r: %s" % (name, p, r.stderr.strip()))
    for p in absent:
        check(p not in r.stderr, "%s: stderr does not contain %r" % (name, p))
    return r


MINIMAL = """name: t
imu_rate_hz: 200
imus:
  - name: a
    preset: mpu9150
  - name: b
    preset: mpu9150
    mounting_rpy_deg: [3, -2, 1]
  - name: c
    preset: mpu9150
    mounting_rpy_deg: [-2, 1, 3]
camera: {render: false}
protocol: {tracks: 2, aided_s: 1.0, open_loop_s: 0.5, calibration_s: 2.0, bac_window: 10}
"""


def float_options(exe, sub):
    """The floating options of a subcommand, from its --help (CLI11 names their type FLOAT)."""
    r = run(exe, [sub, "--help"])
    opts = []
    for line in r.stdout.splitlines():
        words = line.split()
        if len(words) >= 2 and words[0].startswith("--") and words[1].startswith("FLOAT"):
            opts.append(words[0].split(",")[0])
    return opts


def typed_options(exe, sub, prefixes):
    """The options of a subcommand whose --help type starts with one of prefixes (INT, TEXT:NAME)."""
    r = run(exe, [sub, "--help"])
    opts = []
    for line in r.stdout.splitlines():
        words = line.split()
        if len(words) >= 2 and words[0].startswith("--") and words[1].startswith(prefixes):
            opts.append(words[0].split(",")[0])
    return opts


def usage_audit(exe, positionals, out):
    """Issue 22, point 4: every usage error of every subcommand exits 2 naming the subcommand:
    nothing given, an unknown option, a whole-number option given a word, a choice option given a
    name not among its choices. Nothing is written."""
    quick = 20
    cases = 0
    for sub, pos in sorted(positionals.items()):
        expect(exe, [sub], 2, ["bacsim %s: error:" % sub, "required"], timeout=quick)
        expect(exe, [sub] + pos + ["--out", out, "--no-such-option"], 2,
               ["bacsim %s: error:" % sub, "--no-such-option"], timeout=quick)
        cases += 2
        for opt in typed_options(exe, sub, ("INT",)):
            expect(exe, [sub] + pos + ["--out", out, opt, "many"], 2, ["bacsim %s: error: %s" % (sub, opt)],
                   timeout=quick)
            cases += 1
        for opt in typed_options(exe, sub, ("TEXT:NAME",)):
            expect(exe, [sub] + pos + ["--out", out, opt, "bogus"], 2,
                   ["bacsim %s: error: %s: must be one of" % (sub, opt)], timeout=quick)
            cases += 1
    check(cases >= 2 * len(positionals) + 20, "usage errors audited: %d cases" % cases)
    check(not os.path.exists(out) and not os.path.exists(out + ".csv"), "nothing written by usage errors")


def refused_folders(exe, work, good):
    """Issue 22, point 4: compare on a folder that is not a run, and run --out into a non-empty
    folder that is not a run (a simulate output, a person's files) are refused by name, and the
    folder is left as it was."""
    sim = os.path.join(work, "sim_not_a_run")
    r = run(exe, ["simulate", good, "--out", sim, "--quiet"])
    check(r.returncode == 0, "simulate for the folder checks: %s" % r.stderr.strip())
    plain = os.path.join(work, "plain_folder")
    os.makedirs(plain)
    expect(exe, ["compare", plain, sim], 1,
           ["bacsim compare: error: %s is not a bacsim run folder (no scenario.resolved.yaml)" % plain],
           absent=["cannot read"])
    expect(exe, ["compare", sim, sim], 1, ["%s is not a bacsim run folder (no tracks.csv)" % sim])
    before = sorted(os.listdir(sim))
    expect(exe, ["run", good, "--out", sim, "--quiet", "--no-report"], 1,
           ["bacsim run: error: output folder %s is not empty and is not a bacsim run folder (no run.json; "
            "it holds scenario.resolved.yaml, tag_board.png, track_000" % sim, "choose another --out"])
    expect(exe, ["run", good, "--out", sim, "--quiet", "--no-report", "--resume"], 1,
           ["is not a bacsim run folder (no run.json"])
    check(sorted(os.listdir(sim)) == before, "run left the simulate folder as it was: %s" % os.listdir(sim))


def hardening_round_two(exe, work):
    """Issue 23, points 1, 2, 5, 6 and 8: each finding of the campaign, as it was found."""
    quick = 20  # [s] every case below is refused at once; longer is a hang
    fifo = os.path.join(work, "fifo")
    os.mkfifo(fifo)
    out = os.path.join(work, "out2")

    # 1. Inputs: a FIFO is refused, named, before any read (the old code blocked forever).
    expect(exe, ["run", fifo, "--out", out], 1, ["bacsim run: error: %s: not a regular file (a FIFO)" % fifo],
           timeout=quick)
    expect(exe, ["noise", fifo, "--imu", "0", "--seconds", "1", "--out", out + ".csv"], 1,
           ["bacsim noise: error: %s: not a regular file (a FIFO)" % fifo], timeout=quick)
    ds = os.path.join(work, "fifo_dataset")
    os.makedirs(os.path.join(ds, "mav0"))
    os.mkfifo(os.path.join(ds, "mav0", "bacsim_truth.yaml"))
    calib = os.path.join(work, "c.yaml")
    with open(calib, "w") as f:
        f.write("imu_count: 1\n")
    expect(exe, ["fuse", ds, "--calib", calib, "--out", out], 1,
           ["bacsim fuse: error: %s: not a regular file (a FIFO)" % os.path.join(ds, "mav0", "bacsim_truth.yaml")],
           timeout=quick)
    # A folder in place of a file: its name, not "basic_filebuf::underflow ... Is a directory".
    dd = os.path.join(work, "dir_dataset")
    os.makedirs(os.path.join(dd, "mav0", "bacsim_truth.yaml"))
    expect(exe, ["fuse", dd, "--calib", calib, "--out", out], 1,
           ["%s: not a regular file (a folder)" % os.path.join(dd, "mav0", "bacsim_truth.yaml")],
           absent=["basic_filebuf"], timeout=quick)
    check(not os.path.exists(out), "nothing written from refused inputs")

    # 2. Outputs: a FIFO, a device node or a link is refused, named, before anything is written;
    # a missing folder is refused where the command creates none.
    expect(exe, ["noise", "paper", "--imu", "0", "--seconds", "1", "--out", fifo], 1,
           ["bacsim noise: error: %s: not a regular file (a FIFO)" % fifo], timeout=quick)
    check(stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO given as --out is still a FIFO")
    target = os.path.join(work, "target.csv")
    with open(target, "w") as f:
        f.write("mine\n")
    link = os.path.join(work, "link.csv")
    os.symlink(target, link)
    expect(exe, ["noise", "paper", "--imu", "0", "--seconds", "1", "--out", link], 1,
           ["%s: is a symbolic link" % link], timeout=quick)
    check(os.path.islink(link) and open(target).read() == "mine\n", "the link and its target are left alone")
    expect(exe, ["noise", "paper", "--imu", "0", "--seconds", "1", "--out", os.path.join(work, "no", "dir", "n.csv")],
           1, ["%s: the folder %s does not exist" % (os.path.join(work, "no", "dir", "n.csv"),
                                                      os.path.join(work, "no", "dir"))], timeout=quick)
    check(not os.path.exists(os.path.join(work, "no")), "noise creates no folder for --out")
    # calibrate --out /dev/full (as root it replaced the device node and wrote siblings into /dev):
    # a device is refused before stage A, and so is a folder that does not exist.
    sim = os.path.join(work, "sim2")
    good = os.path.join(work, "good2.yaml")
    with open(good, "w") as f:
        f.write(MINIMAL)
    r = run(exe, ["simulate", good, "--out", sim, "--calibration", "--quiet"])
    check(r.returncode == 0, "simulate for the output checks: %s" % r.stderr.strip())
    cal_ds = os.path.join(sim, "calibration")
    if os.path.exists("/dev/full"):
        before = os.lstat("/dev/full")
        expect(exe, ["calibrate", cal_ds, "--out", "/dev/full"], 1,
               ["bacsim calibrate: error: /dev/full: not a regular file (a character device)"], timeout=quick)
        after = os.lstat("/dev/full")
        check(stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev, "/dev/full is still the device")
        check(not os.path.exists("/dev/full-bias.csv") and not os.path.exists("/dev/full-imu.yaml"),
              "no sibling files written into /dev")
    nodir = os.path.join(work, "nonexistent", "dir", "c.yaml")
    expect(exe, ["calibrate", cal_ds, "--out", nodir], 1,
           ["%s: the folder %s does not exist" % (nodir, os.path.dirname(nodir))], timeout=quick)
    check(not os.path.exists(os.path.join(work, "nonexistent")), "calibrate creates no folder for --out")
    # A sibling that is not a regular file is refused before anything is written.
    cal_out = os.path.join(work, "cal2.yaml")
    os.mkfifo(os.path.join(work, "cal2-imu.yaml"))
    expect(exe, ["calibrate", cal_ds, "--out", cal_out], 1,
           ["%s: not a regular file (a FIFO)" % os.path.join(work, "cal2-imu.yaml")], timeout=quick)
    check(not os.path.exists(cal_out) and not os.path.exists(os.path.join(work, "cal2-bias.csv")),
          "no calib.yaml or bias file beside a refused sibling")
    expect(exe, ["fuse", cal_ds, "--calib", fifo, "--out", out], 1, ["%s: not a regular file (a FIFO)" % fifo],
           timeout=quick)
    gyro = os.path.join(cal_ds, "mav0", "imu0", "data.csv")
    expect(exe, ["sync", gyro, os.path.join(cal_ds, "mav0", "imu1", "data.csv"), "--curve", fifo], 1,
           ["bacsim sync: error: %s: not a regular file (a FIFO)" % fifo], timeout=quick)
    # An output folder that is a file is refused, named.
    expect(exe, ["run", good, "--out", target, "--quiet", "--no-report"], 1,
           ["output folder %s: exists and is not a folder" % target], timeout=quick)

    # 5. Bounds: NaN and inf refused for every floating option of every subcommand (exit 2, the
    # option named), before any work; a sweep's grid and its tracks bounded, the bound said.
    positionals = {"run": ["paper"], "sweep": ["paper"], "noise": ["paper"], "simulate": ["paper"],
                   "calibrate": [cal_ds], "fuse": [cal_ds], "evaluate": [cal_ds], "sessions": [good],
                   "sync": [gyro, gyro], "compare": [work, work], "summarize": [work]}
    seen = 0
    for sub, pos in sorted(positionals.items()):
        for opt in float_options(exe, sub):
            for bad in ("nan", "inf", "-nan"):
                seen += 1
                expect(exe, [sub] + pos + ["--out", out, opt, bad], 2,
                       ["bacsim %s: error: %s: must be a number in" % (sub, opt), "got '%s'" % bad], timeout=quick)
    check(seen >= 3 * 40, "floating options found in --help: %d cases" % seen)
    usage_audit(exe, positionals, out)
    refused_folders(exe, work, good)
    expect(exe, ["evaluate", cal_ds, "--out", out, "--calibration-segment", "nan:5"], 2,
           ["bacsim evaluate: error: --calibration-segment: 'nan:5': expected BEGIN:END"], timeout=quick)
    check(not os.path.exists(out), "nothing written by refused NaN options")
    values = ",".join(str(v) for v in range(300))
    expect(exe, ["sweep", "paper", "--out", out, "--set", "protocol.bac_window=" + values,
                 "--set", "camera.synthetic_noise_deg=" + values], 1,
           ["sweep: the grid of 300 x 300 values has more than the 1000 points a sweep may have"], timeout=quick)
    expect(exe, ["sweep", "paper", "--out", out, "--set", "protocol.bac_window=10,20", "--tracks", "60000"], 1,
           ["sweep: 2 points x 60000 tracks = 120000 tracks, more than the 100000 a sweep may run"], timeout=quick)
    check(not os.path.exists(out), "nothing written by refused sweeps")
    short = os.path.join(work, "short.csv")
    expect(exe, ["noise", "paper", "--imu", "0", "--seconds", "1e-9", "--out", short], 2,
           ["bacsim noise: error: --seconds: 0 samples at 342 Hz; a recording has 2..", "got 1e-09"])
    check(not os.path.exists(short), "no CSV from a too-short noise recording")

    # Kalibr's update_rate: the stamps' rate when sensor.yaml's rate_hz disagrees (rate_hz: 1e7
    # for stamps at 200 Hz was copied into calib-imu.yaml); the reader's warning says so.
    long_cal = os.path.join(work, "long2.yaml")
    with open(long_cal, "w") as f:
        f.write(MINIMAL.replace("calibration_s: 2.0", "calibration_s: 20.0"))
    sim_long = os.path.join(work, "sim_long")
    r = run(exe, ["simulate", long_cal, "--out", sim_long, "--calibration", "--quiet"])
    check(r.returncode == 0, "simulate of a 20 s calibration: %s" % r.stderr.strip())
    plain = os.path.join(work, "plain")
    shutil.copytree(os.path.join(sim_long, "calibration"), plain)
    os.remove(os.path.join(plain, "mav0", "bacsim_truth.yaml"))  # a plain recording
    sensor = os.path.join(plain, "mav0", "imu0", "sensor.yaml")
    with open(sensor) as f:
        text = f.read()
    with open(sensor, "w") as f:
        f.write("\n".join("rate_hz: 1e7" if l.startswith("rate_hz:") else l for l in text.split("\n")))
    pc = os.path.join(work, "pc.yaml")
    r = run(exe, ["calibrate", plain, "--out", pc])
    check(r.returncode == 0, "calibrate of the plain recording: %s" % r.stderr.strip())
    check("is not the nominal period" in r.stderr, "the reader warns of rate_hz: %s" % r.stderr.strip()[-300:])
    rates = []
    try:
        with open(os.path.join(work, "pc-imu.yaml")) as f:
            rates = [float(l.split(":")[1]) for l in f if l.strip().startswith("update_rate:")]
    except OSError as e:
        check(False, "pc-imu.yaml: %s" % e)
    check(rates == [200.0, 200.0, 200.0], "calib-imu.yaml states the stamps' rate, not rate_hz: %s" % rates)

    # 6. Messages name the file: a sensor.yaml that is a bare value (yaml-cpp's "operator[] call
    # on a scalar" without the name before); a scenario that is not UTF-8 (invalid run.json).
    with open(sensor, "w") as f:
        f.write("42\n")
    expect(exe, ["calibrate", plain, "--out", os.path.join(work, "pc3.yaml")], 1,
           ["bacsim calibrate: error: %s:1: not a map of keys (a bare value at the top level)" % sensor],
           absent=["operator[]"], timeout=quick)
    latin1 = os.path.join(work, "latin1.yaml")
    with open(latin1, "wb") as f:
        f.write(MINIMAL.replace("name: t", "name: t\xe9st").encode("latin-1"))
    expect(exe, ["run", latin1, "--out", out, "--quiet", "--no-report"], 1,
           ["bacsim run: error: %s:1: not UTF-8 text (byte 0xe9 in column 8)" % latin1], timeout=quick)
    expect(exe, ["sweep", good, "--out", out, "--set", "description=a\xe9b".encode("latin-1").decode("utf-8", "surrogateescape")],
           1, ["not UTF-8 text"], timeout=quick)
    check(not os.path.exists(out), "nothing written from a scenario that is not UTF-8")

    # 8. Output that cannot be completed is removed: a full disk (a file size limit) during
    # noise leaves no partial CSV, during simulate no partial track (the finished ones kept).
    noise_csv = os.path.join(work, "noise_full.csv")
    r = run(exe, ["noise", "paper", "--imu", "0", "--seconds", "600", "--out", noise_csv], max_file_bytes=65536)
    check(r.returncode == 1 and "noise_full.csv: write failed: File too large" in r.stderr,
          "noise on a full disk fails naming the file: %d %s" % (r.returncode, r.stderr.strip()))
    check(not any(n.startswith("noise_full.csv") for n in os.listdir(work)), "no partial CSV or temporary left")
    sim_full = os.path.join(work, "sim_full")
    r = run(exe, ["simulate", good, "--out", sim_full, "--tracks", "3", "--quiet"], max_file_bytes=60000)
    check(r.returncode == 1 and "File too large" in r.stderr,
          "simulate on a full disk fails naming why: %d %s" % (r.returncode, r.stderr.strip()))
    left = sorted(os.listdir(sim_full)) if os.path.isdir(sim_full) else []
    check(not any(n.startswith("track_") for n in left), "no partial track left: %s" % left)
    r = run(exe, ["simulate", good, "--out", sim_full, "--force", "--tracks", "2", "--quiet"])
    check(r.returncode == 0 and sorted(n for n in os.listdir(sim_full) if n.startswith("track_")) ==
          ["track_000", "track_001"], "simulate --force afterwards: whole tracks only: %s" % os.listdir(sim_full))

    # simulate with a camera that sees nothing (tags of 2 cm at 10 m): exit 1 naming why, not
    # exit 0 with "0/46 frames measured".
    blind = os.path.join(work, "blind.yaml")
    with open(blind, "w") as f:
        f.write(MINIMAL.replace("camera: {render: false}", "camera: {render: true}\n"
                                "screen: {distance_m: 10.0, tag_size_m: 0.02}"))
    expect(exe, ["simulate", blind, "--out", os.path.join(work, "sim_blind"), "--quiet"], 1,
           ["bacsim simulate: error: the camera measured no frame in track_000", "check camera and screen in"])


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_cli_test_")
    try:
        out = os.path.join(work, "out")
        # Usage errors: exit 2, "bacsim SUBCOMMAND: error: --option: ...", in words.
        expect(exe, ["frobnicate"], 2, ["bacsim: error: unknown subcommand 'frobnicate' (one of: run"])
        expect(exe, ["noise", "paper", "--imu", "16", "--seconds", "1", "--out", out + ".csv"], 2,
               ["bacsim noise: error: --imu: must be a whole number in 0..15 (an IMU of the scenario, "
                "0-based), got 16"], absent=["179769313"])
        expect(exe, ["run", "paper", "--out", out, "--tracks", "1e9"], 2,
               ["bacsim run: error: --tracks: must be a whole number in 1..100000", "got '1e9'"])
        expect(exe, ["run", "paper", "--out", out, "--tracks", "0"], 2,
               ["bacsim run: error: --tracks: must be a whole number in 1..100000"])
        expect(exe, ["run", "paper", "--out", out, "--seed", "9223372036854775808"], 2,
               ["bacsim run: error: --seed: must be a whole number in 0..9223372036854775807 (a seed), "
                "got 9223372036854775808"])
        expect(exe, ["sweep", "paper", "--out", out, "--set", "protocol.bac_window=10", "--seed", "-1"], 2,
               ["bacsim sweep: error: --seed: must be a whole number in 0..9223372036854775807"])
        expect(exe, ["run", "paper", "--out", out, "--threads", "1000"], 2,
               ["bacsim run: error: --threads: must be a whole number in 0..256"])
        dataset = os.path.join(work, "dataset")
        os.makedirs(dataset)
        calib = os.path.join(work, "calib.yaml")
        with open(calib, "w") as f:
            f.write("imu_count: 1\n")
        expect(exe, ["fuse", dataset, "--calib", calib, "--out", out, "--bac2", "1,1"], 2,
               ["bacsim fuse: error: --bac2: the two IMUs of BAC-2 must differ, got '1,1'"])
        # BAC's window has one name on the command line, --bac-window (protocol.bac_window); the
        # old --window still parses, with a warning, and takes the same range.
        expect(exe, ["fuse", dataset, "--calib", calib, "--out", out, "--bac-window", "0"], 2,
               ["bacsim fuse: error: --bac-window: must be a whole number in 1..1000000"])
        expect(exe, ["evaluate", dataset, "--out", out, "--bac-window", "0"], 2,
               ["bacsim evaluate: error: --bac-window: must be a whole number in 1..1000000"])
        expect(exe, ["fuse", dataset, "--calib", calib, "--out", out, "--window", "0"], 2,
               ["bacsim fuse: error: --window: must be a whole number in 1..1000000"])
        expect(exe, ["fuse", dataset, "--calib", calib, "--out", out, "--window", "20"], 1,
               ["bacsim: warning: --window is now --bac-window"])
        expect(exe, ["fuse", dataset, "--calib", calib, "--out", out, "--criterion", "best"], 2,
               ["bacsim fuse: error: --criterion: must be one of stage_b, replay, got 'best'"])
        expect(exe, ["fuse", dataset, "--calib", calib, "--out", out, "--open-loop-s", "0.04"], 2,
               ["bacsim fuse: error: --open-loop-s: must be a number in [0.05, 3600]"])
        expect(exe, ["run", "paper", "--out", out, "--truth-cache", ""], 2,
               ["bacsim run: error: --truth-cache: must be a folder or 'off', got ''"])
        expect(exe, ["run", "paper", "--out", out, "--truth-cache", "OFF"], 2,
               ["bacsim run: error: --truth-cache: 'OFF' is ambiguous: write 'off' to turn the cache off, "
                "or ./OFF for a folder of that name"])
        expect(exe, ["sweep", "paper", "--out", out, "--set", "protocol.bac_window=10", "--truth-cache", calib], 2,
               ["bacsim sweep: error: --truth-cache: %s: exists and is not a folder" % calib])
        check(not os.path.exists(out), "nothing written by refused commands")

        # Bad scenario files: exit 1, file:line:key, before any work.
        sc = os.path.join(work, "window.yaml")
        with open(sc, "w") as f:
            f.write(MINIMAL.replace("bac_window: 10", "bac_window: 301"))
        expect(exe, ["run", sc, "--out", out], 1,
               ["bacsim run: error: %s:13: 'protocol.bac_window': BAC window p = 301 must be in [1, 30]" % sc])
        zero = os.path.join(work, "zero.yaml")
        with open(zero, "w") as f:
            f.write("base: /dev/zero\n" + MINIMAL)
        expect(exe, ["run", zero, "--out", out], 1,
               ["%s:1: 'base': /dev/zero: not a regular file" % zero])
        expect(exe, ["run", work, "--out", out], 1, ["%s: not a regular file (a folder)" % work])
        check(not os.path.exists(out), "nothing written by refused scenarios")

        hardening_round_two(exe, work)

        # simulate refuses a non-empty folder unless --force.
        full = os.path.join(work, "full")
        os.makedirs(full)
        with open(os.path.join(full, "keep.txt"), "w") as f:
            f.write("mine\n")
        good = os.path.join(work, "good.yaml")
        with open(good, "w") as f:
            f.write(MINIMAL)
        expect(exe, ["simulate", good, "--out", full], 1,
               ["bacsim simulate: error: --out %s: the folder is not empty" % full, "--force"])
        check(sorted(os.listdir(full)) == ["keep.txt"], "simulate left the non-empty folder alone")

        # --truth-cache off: nothing under DIR/truth, and the same bytes as with the cache, for run
        # and sweep (whose points then each simulate their tracks). 20 s of calibration: stage A holds.
        long_cal = os.path.join(work, "long_calibration.yaml")
        with open(long_cal, "w") as f:
            f.write(MINIMAL.replace("calibration_s: 2.0", "calibration_s: 20.0"))
        def slurp(path):
            try:
                with open(path, "rb") as f:
                    return f.read()
            except OSError as e:
                return "unreadable: %s" % e
        for sub, extra, files in (("run", [], ["summary.json", "tracks.csv"]),
                                  ("sweep", ["--set", "systematic_scale=0,1"],
                                   ["sweep.csv", "points/00_systematic_scale=0/summary.json",
                                    "points/01_systematic_scale=1/tracks.csv"])):
            cached, uncached = os.path.join(work, sub + "_cached"), os.path.join(work, sub + "_uncached")
            for d, opt in ((cached, []), (uncached, ["--truth-cache", "off"])):
                r = run(exe, [sub, long_cal, "--out", d, "--quiet", "--no-report"] + extra + opt)
                check(r.returncode == 0, "%s %s: exit 0: %s" % (sub, " ".join(opt), r.stderr.strip()))
            check(os.path.isdir(os.path.join(cached, "truth")), "%s caches the truth in DIR/truth by default" % sub)
            check(not os.path.exists(os.path.join(uncached, "truth")), "%s --truth-cache off writes no DIR/truth" % sub)
            check(not os.path.exists("off"), "%s --truth-cache off creates no folder 'off'" % sub)
            for f in files:
                a, b = slurp(os.path.join(cached, f)), slurp(os.path.join(uncached, f))
                check(isinstance(a, bytes) and a == b, "%s: %s the same with and without the cache" % (sub, f))

        # A corrupt gyro sample (1e154) in a dataset: refused naming the sample, no calib.yaml.
        data = os.path.join(work, "sim")
        r = run(exe, ["simulate", good, "--out", data, "--calibration"])
        check(r.returncode == 0, "simulate: exit 0: %s" % r.stderr.strip())
        csvs = []
        for p in sorted(glob.glob(os.path.join(data, "calibration", "**", "data.csv"), recursive=True)):
            with open(p) as f:
                if "w_RS_S_x" in f.readline():
                    csvs.append(p)  # a gyro file, whatever the folder layout
        check(len(csvs) >= 2, "calibration dataset has IMU CSVs: %s" % csvs)
        if csvs:
            with open(csvs[0]) as f:
                lines = f.read().split("\n")
            cells = lines[101].split(",")
            cells[1] = "1e154"
            lines[101] = ",".join(cells)
            with open(csvs[0], "w") as f:
                f.write("\n".join(lines))
            cal = os.path.join(work, "cal.yaml")
            r = run(exe, ["calibrate", os.path.join(data, "calibration"), "--out", cal])
            check(r.returncode != 0, "calibrate of a 1e154 sample fails, got %d" % r.returncode)
            check("bacsim calibrate: error:" in r.stderr and ("1e+154" in r.stderr or "1e154" in r.stderr),
                  "calibrate names the corrupt sample: %s" % r.stderr.strip())
            check(not os.path.exists(cal), "no calib.yaml from a refused calibration")

        # A stage A that cannot work (no rotation: nothing observable) stops the run, exit 3,
        # said on stderr although it is not a terminal, and no calib.yaml.
        static = os.path.join(work, "static.yaml")
        with open(static, "w") as f:
            f.write(MINIMAL + "calibration_motion: {kind: static}\n")
        run_out = os.path.join(work, "run_static")
        # A motionless calibration track: the camera-IMU offset cannot be found (the correlation
        # peak is refused), so the run stops before stage A, naming the likely cause.
        r = expect(exe, ["run", static, "--out", run_out, "--quiet", "--no-report"], 1,
                   ["bacsim run: error: time offset: peak correlation", "too little motion"])
        check(not os.path.exists(os.path.join(run_out, "calib.yaml")), "no calib.yaml from a failed stage A")

        # A stage A whose model does not hold (imu1's scale jumps by ~20 % every 2 s while stage A
        # fits one constant C): no constant C stands for the track's C(t). Exit 3, said on
        # stderr although it is not a terminal, no calib.yaml; with --accept-suspect the tracks
        # run, exit 0, and the verdict is withheld on stderr and in summary.json.
        jumpy = os.path.join(work, "jumpy.yaml")
        with open(jumpy, "w") as f:
            f.write(MINIMAL.replace("    mounting_rpy_deg: [3, -2, 1]\n",
                                    "    mounting_rpy_deg: [3, -2, 1]\n"
                                    "    scale_regime: {sigma: [0.2, 0.2, 0.2], mean_dwell_s: 2.0}\n")
                    .replace("calibration_s: 2.0", "calibration_s: 20.0"))
        run_out = os.path.join(work, "run_jumpy")
        expect(exe, ["run", jumpy, "--out", run_out, "--quiet", "--no-report"], 3,
               ["bacsim run: error: stage A failed: imu1: ", "the true C(t) moves by", "no constant C stands for it",
                "pass --accept-suspect"])
        check(not os.path.exists(os.path.join(run_out, "calib.yaml")), "no calib.yaml from a suspect stage A")
        check(not os.path.exists(os.path.join(run_out, "summary.json")), "no summary.json from a suspect stage A")
        run_out = os.path.join(work, "run_jumpy_accepted")
        r = expect(exe, ["run", jumpy, "--out", run_out, "--quiet", "--no-report", "--accept-suspect"], 0,
                   ["bacsim: stage A failed: imu1: ", "bacsim: no verdict: stage A failed: imu1: "])
        try:
            with open(os.path.join(run_out, "summary.json")) as f:
                summary = json.load(f)
            withheld = summary.get("verdict_withheld", [])
            check(len(withheld) == 1 and withheld[0].startswith("stage A failed: imu1: "),
                  "summary.json withholds the verdict: %r" % withheld)
        except (OSError, ValueError) as e:
            check(False, "summary.json of the accepted run: %s" % e)
        check("no verdict: stage A failed" in r.stdout, "the printed table says no verdict: %s" % r.stdout[-400:])

        # Ctrl-C during `simulate`: acknowledged on stderr, exit 130, the track under way removed,
        # every folder left a whole dataset, and the count said matches the folders kept.
        rendered = os.path.join(work, "rendered.yaml")
        with open(rendered, "w") as f:
            f.write(MINIMAL.replace("camera: {render: false}", "camera: {render: true}"))
        sim_out = os.path.join(work, "sim_interrupted")
        p = subprocess.Popen([exe, "simulate", rendered, "--tracks", "50", "--out", sim_out],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        first = p.stdout.readline()
        p.send_signal(signal.SIGINT)
        rest, err = p.communicate(timeout=120)
        check(first.startswith(os.path.join(sim_out, "track_000") + ":"), "simulate printed a track: %r" % first)
        check(p.returncode == 130, "simulate interrupted: exit status %d, expected 130; %s" % (p.returncode, err))
        check("bacsim: interrupt received" in err, "the interrupt is acknowledged: %s" % err)
        kept = sorted(d for d in os.listdir(sim_out) if d.startswith("track_"))
        check("interrupted: %d finished track(s) kept" % len(kept) in err,
              "simulate says how many tracks it kept (%d): %s" % (len(kept), err))
        check(0 < len(kept) < 50, "simulate stopped early: %d tracks" % len(kept))
        for d in kept:
            check(os.path.isfile(os.path.join(sim_out, d, "mav0", "imu2", "data.csv")) and
                  os.path.isfile(os.path.join(sim_out, d, "mav0", "state_groundtruth_estimate0", "data.csv")),
                  "kept track %s is a whole dataset" % d)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all CLI bad-input checks passed")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: test_cli_errors.py BACSIM_EXE")
    sys.exit(main(sys.argv[1]))
