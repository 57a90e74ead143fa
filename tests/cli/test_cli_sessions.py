#!/usr/bin/env python3
"""CTest check of `bacsim sessions` through the real command line:

    test_cli_sessions.py BACSIM_EXE

Recordings from `bacsim simulate` (two calibration recordings, three short tracks). Checks the exit
status and messages (0 done; 1 and file:line:'key' for a bad collection, nothing written; 1 for a
folder of another collection; 3 and "no verdict" naming a failed recording, 0 and "LEFT OUT" with
--accept-suspect), that two shards print what is missing and exit 0 until the last one pools, and
that their pooled files are byte-identical to one run's."""

import os
import shutil
import sys
import tempfile

from cli_util import check, finish, run, slurp, three_imu_scenario

SCENARIO = three_imu_scenario("{tracks: 2, aided_s: 4.0, open_loop_s: 2.0, calibration_s: 20.0, bac_window: 10}")

COLLECTION = """sessions:
  - name: morning
    calibration: simA/calibration
    recordings: [simA/track_000, simA/track_001]
  - name: afternoon
    calibration: simB/calibration
    recordings: [simB/track_000]
"""

WINDOWS = ["--aided-s", "2", "--open-loop-s", "1", "--stride-s", "1", "--no-report"]
POOLED = ["tracks.csv", "axis_choice.csv", "exclusions.csv", "summary.json", "sessions.csv"]


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_cli_sessions_")
    try:
        with open(os.path.join(work, "t.yaml"), "w") as f:
            f.write(SCENARIO)
        for name, seed in (("simA", "3"), ("simB", "5")):
            r = run(exe, ["simulate", "t.yaml", "--out", name, "--calibration", "--seed", seed, "--tracks", "2"], work)
            check(r.returncode == 0, "simulate %s: exit 0: %s" % (name, r.stderr.strip()))
        with open(os.path.join(work, "coll.yaml"), "w") as f:
            f.write(COLLECTION)

        # One run: exit 0, the pool and the per-session table printed.
        r = run(exe, ["sessions", "coll.yaml", "--out", "whole"] + WINDOWS, work)
        check(r.returncode == 0, "sessions: exit 0: %s" % r.stderr.strip())
        check("3 recordings: 3 evaluated" in r.stdout, "sessions says what it evaluated: %s" % r.stdout[:300])
        check("per session:" in r.stdout and "  morning: 2 recordings" in r.stdout,
              "sessions prints the per-session breakdown: %s" % r.stdout[-600:])
        for f in POOLED:
            check(os.path.isfile(os.path.join(work, "whole", f)), "sessions wrote %s" % f)

        # Two shards: the first prints what is missing and exits 0, the second pools; the same bytes.
        r = run(exe, ["sessions", "coll.yaml", "--out", "sharded", "--shard", "1/2"] + WINDOWS, work)
        check(r.returncode == 0, "shard 1/2: exit 0: %s" % r.stderr.strip())
        check("not pooled yet: 1 of 3 recordings not done: morning/track_001" in r.stdout,
              "shard 1/2 names what is missing: %s" % r.stdout)
        check(not os.path.exists(os.path.join(work, "sharded", "summary.json")), "shard 1/2 does not pool")
        r = run(exe, ["sessions", "coll.yaml", "--out", "sharded", "--shard", "2/2"] + WINDOWS, work)
        check(r.returncode == 0, "shard 2/2: exit 0: %s" % r.stderr.strip())
        for f in POOLED:
            check(slurp(os.path.join(work, "sharded", f)) == slurp(os.path.join(work, "whole", f)),
                  "shards: %s byte-identical to one run's" % f)
        r = run(exe, ["sessions", "coll.yaml", "--out", "sharded", "--resume"] + WINDOWS, work)
        check(r.returncode == 0 and "0 evaluated, 3 done already" in r.stdout,
              "a rerun only pools: %s %s" % (r.stdout[:200], r.stderr.strip()))

        # Another collection, or other options, into the same folder: refused.
        r = run(exe, ["sessions", "coll.yaml", "--out", "whole", "--no-report"], work)
        check(r.returncode == 1 and "bacsim sessions: error: output folder whole holds a different collection run"
              in r.stderr and "options differ: aided_s 2 there, 10 here" in r.stderr,
              "other options refused: %d %s" % (r.returncode, r.stderr.strip()))

        # A bad collection: exit 1, file:line:'key', nothing written.
        bad = os.path.join(work, "bad.yaml")
        with open(bad, "w") as f:
            f.write(COLLECTION.replace("recordings: [simB/track_000]", "recordings: [simB/track_009]"))
        r = run(exe, ["sessions", "bad.yaml", "--out", "bad_out"] + WINDOWS, work)
        check(r.returncode == 1 and "bad.yaml:7: 'sessions[1].recordings[0]': " in r.stderr and
              "simB/track_009: no such folder" in r.stderr, "missing folder named: %s" % r.stderr.strip())
        with open(bad, "w") as f:
            f.write(COLLECTION.replace("    calibration: simB", "    calibrate: simB"))
        r = run(exe, ["sessions", "bad.yaml", "--out", "bad_out"] + WINDOWS, work)
        check(r.returncode == 1 and "bad.yaml:6: unknown key 'sessions[1].calibrate'; did you mean 'calibration'?"
              in r.stderr, "unknown key named: %s" % r.stderr.strip())
        check(not os.path.exists(os.path.join(work, "bad_out")), "nothing written for a bad collection")

        # A recording that cannot be evaluated (no reference): exit 3, the verdict withheld naming it;
        # with --accept-suspect it is left out, loudly, exit 0.
        broken = os.path.join(work, "simB", "broken")
        shutil.copytree(os.path.join(work, "simB", "track_001"), broken)
        for d in ("attitude0", "state_groundtruth_estimate0"):
            shutil.rmtree(os.path.join(broken, "mav0", d), ignore_errors=True)
        with open(os.path.join(work, "broken.yaml"), "w") as f:
            f.write(COLLECTION.replace("[simB/track_000]", "[simB/track_000, simB/broken]"))
        r = run(exe, ["sessions", "broken.yaml", "--out", "broken_out"] + WINDOWS, work)
        check(r.returncode == 3, "a failed recording: exit 3, got %d: %s" % (r.returncode, r.stderr.strip()))
        check("bacsim sessions: warning: afternoon/broken: failed: " in r.stderr and
              "bacsim sessions: no verdict: recording afternoon/broken failed: " in r.stderr,
              "the failed recording is named: %s" % r.stderr.strip())
        r = run(exe, ["sessions", "broken.yaml", "--out", "broken_out", "--accept-suspect"] + WINDOWS, work)
        check(r.returncode == 0, "--accept-suspect: exit 0, got %d: %s" % (r.returncode, r.stderr.strip()))
        check("bacsim sessions: warning: LEFT OUT of the pool (--accept-suspect): afternoon/broken: failed: "
              in r.stderr and "no verdict" not in r.stderr, "left out loudly: %s" % r.stderr.strip())
        check(slurp(os.path.join(work, "broken_out", "tracks.csv")) == slurp(os.path.join(work, "whole", "tracks.csv")),
              "--accept-suspect pools the other recordings")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: test_cli_sessions.py BACSIM_EXE")
    sys.exit(main(sys.argv[1]))
