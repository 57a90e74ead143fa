#!/usr/bin/env python3
"""CTest check of `bacsim run --until-verdict` and `bacsim power` end to end:

    test_cli_sequential.py BACSIM_EXE

On a small three-IMU scenario with a synthetic camera and the true calibration (seconds a track):
- with one IMU's axes badly drifting (BAC far better than AVE), looks of 12 tracks up to 36 with
  Pocock-type spending stop at look 1: sequential.json holds that one look, only tracks 0..11 are
  run, the headline says it is a sequential verdict;
- deleting that last look from sequential.json and resuming reproduces sequential.json and
  summary.json byte for byte; two shards of the same run and `bacsim summarize` give the same bytes;
- with three equal IMUs and looks of 4 up to 8 tracks, no verdict is possible (too few tracks), so
  the run takes both looks and stops at the last one; killed (-9) after its first look on one
  thread and resumed, it gives the same sequential.json and summary.json;
- `bacsim power` on the first run writes power.json and says "to detect +10 % at 1 s: about N
  tracks", and the report states it;
- usage errors exit 2 naming the option; a resume with another plan is refused naming the option."""

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_util import check, finish, run, slurp, three_imu_scenario  # noqa: E402

PROTOCOL = "{tracks: 36, aided_s: 4.0, open_loop_s: 2.0, calibration_s: 20.0, bac_window: 10, stage_a: truth}"

# imu a's bias drifts fast (tau 1 s, 0.5 deg/s): stage B cannot follow it, BAC leaves its axes out,
# AVE averages a third of its error in.
EFFECT = """name: seq-effect
imu_rate_hz: 200
imus:
  - name: a
    preset: mpu9150
    bias_drift: {sigma: [8.7e-3, 8.7e-3, 8.7e-3], tau_s: 1.0}
  - name: b
    preset: mpu9150
    mounting_rpy_deg: [3, -2, 1]
  - name: c
    preset: mpu9150
    mounting_rpy_deg: [-2, 1, 3]
camera: {render: false}
protocol: %s
""" % PROTOCOL

EQUAL = three_imu_scenario("{tracks: 8, aided_s: 4.0, open_loop_s: 2.0, calibration_s: 20.0, bac_window: 10, "
                           "stage_a: truth}").replace("name: t\n", "name: seq-equal\n", 1)

SEQ = ["--until-verdict", "--look-every", "12", "--max-tracks", "36", "--spending", "pocock"]
QUIET = ["--no-report", "--quiet", "--threads", "2"]


def tracks_done(out):
    d = os.path.join(out, "tracks")
    return sorted(n for n in os.listdir(d) if os.path.exists(os.path.join(d, n, "done"))) if os.path.isdir(d) else []


def main(exe):
    tmp = tempfile.mkdtemp(prefix="bacsim_sequential_")
    try:
        eff = os.path.join(tmp, "effect.yaml")
        equal = os.path.join(tmp, "equal.yaml")
        with open(eff, "w") as f:
            f.write(EFFECT)
        with open(equal, "w") as f:
            f.write(EQUAL)

        # Stops at look 1 with the effect.
        a = os.path.join(tmp, "a")
        r = run(exe, ["run", eff, "--out", a] + SEQ + QUIET, tmp)
        check(r.returncode == 0, "run --until-verdict: exit %d: %s" % (r.returncode, r.stderr[-800:]))
        print(r.stdout)
        seq = json.loads(slurp(os.path.join(a, "sequential.json")))
        check(len(seq["looks"]) == 1 and seq["looks"][0]["verdict"] and seq["stopped"],
              "the effect stops at look 1: %s" % json.dumps(seq["looks"]))
        check(seq["plan"]["look_tracks"] == [12, 24, 36], "looks at 12, 24, 36: %s" % seq["plan"]["look_tracks"])
        check(len(tracks_done(a)) == 12, "only the 12 tracks of look 1 are run: %d" % len(tracks_done(a)))
        summary = json.loads(slurp(os.path.join(a, "summary.json")))
        check(summary.get("sequential", {}).get("look") == 1, "summary.json says look 1")
        check(summary["tracks"]["total"] == 12, "the summary is of 12 tracks: %s" % summary["tracks"])
        bac = next(m for m in summary["methods"] if m["method"] == "bac")
        check("sequential verdict: look 1 of at most 3, 12 tracks used of at most 36" in bac["headline"],
              "the headline says it is a sequential verdict: %s" % bac["headline"])
        check("sequential look 1 of at most 3" in r.stdout, "run prints the look")
        want_seq, want_sum = slurp(os.path.join(a, "sequential.json")), slurp(os.path.join(a, "summary.json"))

        # Resume after deleting the last look: the same bytes.
        seq["looks"] = seq["looks"][:-1]
        seq["stopped"], seq["stop_reason"] = False, ""
        with open(os.path.join(a, "sequential.json"), "w") as f:
            json.dump(seq, f)
        os.remove(os.path.join(a, "summary.json"))
        r = run(exe, ["run", eff, "--out", a, "--resume"] + SEQ + QUIET, tmp)
        check(r.returncode == 0, "resume: exit %d: %s" % (r.returncode, r.stderr[-800:]))
        check(slurp(os.path.join(a, "sequential.json")) == want_seq, "resume reproduces sequential.json")
        check(slurp(os.path.join(a, "summary.json")) == want_sum, "resume reproduces summary.json")
        # Resuming a stopped run runs nothing and keeps the bytes.
        r = run(exe, ["run", eff, "--out", a, "--resume"] + SEQ + QUIET, tmp)
        check(r.returncode == 0 and "stopped" in r.stdout, "resume of a stopped run: %s %s" % (r.stdout, r.stderr))
        check(slurp(os.path.join(a, "summary.json")) == want_sum and len(tracks_done(a)) == 12,
              "a stopped run stays as it was")

        # Two shards, then summarize: the same look (a summarize before the second is refused).
        b = os.path.join(tmp, "b")
        for k in (1, 2):
            if k == 2:
                r = run(exe, ["summarize", b, "--no-report"], tmp)
                check(r.returncode == 1 and "look 1 of the sequential run needs tracks 0..11, 6 missing" in r.stderr,
                      "summarize with a shard missing is refused, naming the tracks: %d %s" % (r.returncode, r.stderr))
            r = run(exe, ["run", eff, "--out", b, "--shard", "%d/2" % k] + SEQ + QUIET, tmp)
            check(r.returncode == 0, "shard %d: exit %d: %s" % (k, r.returncode, r.stderr[-800:]))
        check(len(tracks_done(b)) == 12, "the shards run look 1's tracks: %d" % len(tracks_done(b)))
        r = run(exe, ["summarize", b, "--no-report"], tmp)
        check(r.returncode == 0, "summarize of the shards: exit %d: %s" % (r.returncode, r.stderr[-800:]))
        check(slurp(os.path.join(b, "sequential.json")) == want_seq, "shards + summarize: sequential.json as one run's")
        check(slurp(os.path.join(b, "summary.json")) == want_sum, "shards + summarize: summary.json as one run's")
        r = run(exe, ["run", eff, "--out", b, "--shard", "1/2"] + SEQ + QUIET, tmp)
        check(r.returncode == 0 and "nothing to run" in r.stdout, "a shard of a stopped run does nothing: %s" % r.stdout)

        # No verdict possible: both looks, stop at the last.
        c = os.path.join(tmp, "c")
        r = run(exe, ["run", equal, "--out", c, "--until-verdict", "--look-every", "4"] + QUIET, tmp)
        check(r.returncode == 0, "equal IMUs: exit %d: %s" % (r.returncode, r.stderr[-800:]))
        seq = json.loads(slurp(os.path.join(c, "sequential.json")))
        check([l["tracks"] for l in seq["looks"]] == [4, 8] and not any(l["verdict"] for l in seq["looks"])
              and seq["stopped"] and seq["stop_reason"].startswith("last look"),
              "two looks without a verdict, stopped at the last: %s" % json.dumps(seq))

        # Killed (-9) after its first look, on one thread, and resumed: the same bytes as the run above.
        d = os.path.join(tmp, "d")
        p = subprocess.Popen([exe, "run", equal, "--out", d, "--until-verdict", "--look-every", "4", "--no-report",
                              "--quiet", "--threads", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 300
        while time.time() < deadline and p.poll() is None:
            try:
                if json.loads(slurp(os.path.join(d, "sequential.json")))["looks"]:
                    break
            except (ValueError, TypeError, KeyError):
                pass
            time.sleep(0.05)
        killed = p.poll() is None
        if killed:
            p.send_signal(signal.SIGKILL)
        p.wait()
        r = run(exe, ["run", equal, "--out", d, "--until-verdict", "--look-every", "4", "--resume"] + QUIET, tmp)
        print("killed after look 1: %s; resumed: exit %d" % (killed, r.returncode))
        check(r.returncode == 0, "resume after kill -9: exit %d: %s" % (r.returncode, r.stderr[-800:]))
        for name in ("sequential.json", "summary.json"):
            check(slurp(os.path.join(d, name)) == slurp(os.path.join(c, name)),
                  "kill -9 + resume on 1 thread: %s as the uninterrupted 2-thread run's" % name)

        # Power from the first run; the report states it.
        r = run(exe, ["power", a, "--effect", "10", "--resamples", "200", "--no-report"], tmp)
        check(r.returncode == 0, "power: exit %d: %s" % (r.returncode, r.stderr[-800:]))
        check("to detect +10 % at 1 s: " in r.stdout, "power states the tracks at 1 s: %s" % r.stdout)
        pw = json.loads(slurp(os.path.join(a, "power.json")))
        check(pw["effect_pct"] == 10 and len(pw["horizons"]) == len(summary["test_horizons_s"]) and pw["pilot_tracks"] == 12,
              "power.json: %s" % json.dumps(pw)[:400])
        r = run(exe, ["summarize", a], tmp)
        report = slurp(os.path.join(a, "report.md"))
        check(r.returncode == 0 and b"to detect +10 % at 1 s: " in report and b"Sequential verdict: look 1" in report,
              "the report states the power and the sequential look (exit %d %s)" % (r.returncode, r.stderr[-400:]))

        # Usage errors.
        for args, option in [(["run", eff, "--out", os.path.join(tmp, "x"), "--look-every", "5"], "--look-every"),
                             (["run", eff, "--out", os.path.join(tmp, "x"), "--until-verdict", "--tracks", "5",
                               "--max-tracks", "6"], "--max-tracks"),
                             (["run", eff, "--out", os.path.join(tmp, "x"), "--until-verdict", "--spending", "x"],
                              "--spending"),
                             (["run", eff, "--out", a, "--resume"], "--until-verdict"),
                             (["power", a, "--effect", "0"], "--effect"),
                             (["power", a], "--effect"),
                             (["power", a, "--effect", "10", "--power", "1.5"], "--power")]:
            r = run(exe, args, tmp)
            check(r.returncode == 2 and option in r.stderr,
                  "bacsim %s: exit %d (want 2) naming %s: %s" % (" ".join(args[:1] + args[2:]), r.returncode, option,
                                                                r.stderr.strip()))
        r = run(exe, ["run", eff, "--out", a, "--resume", "--until-verdict", "--look-every", "6", "--max-tracks", "36"],
                tmp)
        check(r.returncode == 1 and "--look-every" in r.stderr, "resume with another plan: %d %s" % (r.returncode,
                                                                                                 r.stderr))
        check(not os.path.exists(os.path.join(tmp, "x")), "nothing written for a usage error")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: test_cli_sequential.py BACSIM_EXE")
    sys.exit(main(sys.argv[1]))
