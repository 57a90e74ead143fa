#!/usr/bin/env python3
"""CTest check of the runner's time accounting (timings.json):

    test_cli_timings.py BACSIM_EXE

A short rendered `paper` run (4 tracks, one thread) with its report: timings.json must hold every
stage's wall and CPU entry (the camera's stages, stages B and C, the rest of a track, the serial
stage A solve, summary and report), explained_wall must be the stages' sum (thread stages divided
by the threads, plus the serial ones) and explained_fraction its share of total_wall, which must
be within 10 % of 1: the stages account for the run's wall time. A consistency check of the
accounting, not a speed test (no time limit is asserted); `run` prints the same check."""

import json
import math
import os
import re
import shutil
import sys
import tempfile

from cli_util import check, finish, run

THREAD_STAGES = (["stage_a_" + s for s in ("setup", "render", "noise", "detect", "track", "pose", "simulate")] +
                 ["tracks_" + s for s in ("setup", "render", "noise", "detect", "track", "pose", "simulate",
                                          "stage_b", "stage_c", "other")])
SERIAL_STAGES = ["stage_a_solve", "summary", "report"]


def main():
    exe = sys.argv[1]
    tmp = tempfile.mkdtemp(prefix="bacsim_timings_")
    try:
        out = os.path.join(tmp, "run")
        r = run(exe, ["run", "paper", "--tracks", "4", "--threads", "1", "--out", out, "--quiet"], tmp)
        check(r.returncode == 0, "run exits 0, got %d: %s" % (r.returncode, r.stderr[-2000:]))
        if r.returncode != 0:
            return finish()
        with open(os.path.join(out, "timings.json"), encoding="utf-8") as f:
            doc = json.load(f)
        check(doc.get("format") == "bacsim-timings", "format is bacsim-timings")
        check(doc.get("threads") == 1, "threads is 1, got %r" % doc.get("threads"))
        check(doc.get("tracks_run") == 4, "tracks_run is 4, got %r" % doc.get("tracks_run"))
        t = doc.get("timings_s", {})
        for k, v in sorted(t.items()):
            check(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0, "%s = %r is a number >= 0" % (k, v))
        for stage in THREAD_STAGES + SERIAL_STAGES:
            for key in (stage, stage + "_cpu"):
                check(key in t, "timings_s has %s" % key)
        check("tracks_stage_b_c" not in t, "stages B and C are separate entries (no tracks_stage_b_c)")
        for key in ("tracks_render_cpu", "tracks_stage_b_cpu", "tracks_stage_c_cpu", "report_cpu"):
            check(t.get(key, 0) > 0, "%s > 0 (got %r)" % (key, t.get(key)))
        # A thread's CPU time never exceeds its wall time (1 ms and 1e-4 of slack: rounding).
        for stage in THREAD_STAGES:
            if stage in t and stage + "_cpu" in t:
                check(t[stage + "_cpu"] <= t[stage] * (1 + 1e-4) + 1e-3,
                      "%s_cpu %.4g <= %s %.4g" % (stage, t[stage + "_cpu"], stage, t[stage]))
        want = sum(t.get(s, 0) for s in THREAD_STAGES) / doc.get("threads", 1) + sum(t.get(s, 0) for s in SERIAL_STAGES)
        got = t.get("explained_wall", float("nan"))
        check(math.isclose(got, want, rel_tol=1e-4), "explained_wall %.6g is the stages' sum %.6g" % (got, want))
        total = t.get("total_wall", float("nan"))
        frac = t.get("explained_fraction", float("nan"))
        check(math.isclose(frac, got / total, rel_tol=1e-4),
              "explained_fraction %.6g = explained_wall / total_wall %.6g" % (frac, got / total))
        check(t.get("report", 0) < total, "total_wall includes the report")
        check(abs(frac - 1.0) <= 0.10, "the stages explain the wall time within 10 %%: %.1f s of %.1f s (%.1f %%)"
              % (got, total, 100 * frac))
        m = re.search(r"timings: the stages explain ([0-9.]+) s of the run's ([0-9.]+) s wall time \(([0-9.]+) %, "
                      r"report included\)", r.stdout)
        check(m is not None, "run prints the explained-vs-wall check with the report:\n" + r.stdout[-1500:])
        if m:
            check(abs(float(m.group(3)) - 100 * frac) < 0.06, "the printed share %s %% is timings.json's %.2f %%"
                  % (m.group(3), 100 * frac))
        print("explained %.2f s of %.2f s wall (%.1f %%)" % (got, total, 100 * frac))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    sys.exit(main())
