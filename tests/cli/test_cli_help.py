#!/usr/bin/env python3
"""CTest check of what the bacsim command line tells a person learning it:

    test_cli_help.py BACSIM_EXE

bare `bacsim` prints the subcommand list and exits 0; every --help (top level and each
subcommand) has no line over 100 columns and an "Example:" of its own subcommand; a mistyped
subcommand, option or scenario name is a usage error (exit 2) that suggests the nearest name,
and an unknown scenario lists the shipped ones. And what a small run prints: the headline's Holm
p-values that its header announces, the report's path once, stage A's duration as "20 s" on a
terminal (a pseudo-terminal here)."""

import os
import pty
import re
import shutil
import subprocess
import sys
import tempfile
import threading

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_util import check, finish, run, three_imu_scenario  # noqa: E402

WIDTH = 100


def subcommands(help_text):
    """The subcommand names of the top-level help (the lines under SUBCOMMANDS:)."""
    names, inside = [], False
    for line in help_text.splitlines():
        if line.strip().upper().startswith("SUBCOMMANDS"):
            inside = True
            continue
        if inside and line.startswith("  ") and not line.startswith("   ") and line.split():
            names.append(line.split()[0])
        elif inside and line and not line.startswith(" "):
            inside = False
    return names


def check_help(exe, args, name, cwd):
    r = run(exe, args + ["--help"], cwd)
    check(r.returncode == 0, "%s --help: exit 0, got %d: %s" % (name, r.returncode, r.stderr.strip()))
    lines = r.stdout.splitlines()
    check(len(lines) > 3, "%s --help prints a help text" % name)
    for line in lines:
        check(len(line) <= WIDTH, "%s --help: a line of %d > %d columns: %r" % (name, len(line), WIDTH, line))
    check("Example:" in r.stdout, "%s --help has an 'Example:' line" % name)
    if args:
        after = r.stdout.split("Example:", 1)[-1]
        check(("bacsim " + args[0] + " ") in after, "%s --help: the example uses %s: %r" % (name, args[0], after))
    return r.stdout


def expect_usage(exe, args, parts, cwd):
    r = run(exe, args, cwd)
    name = " ".join(args)
    check(r.returncode == 2, "%s: exit 2, got %d: %s" % (name, r.returncode, r.stderr.strip()))
    for p in parts:
        check(p in r.stderr, "%s: stderr contains %r: %s" % (name, p, r.stderr.strip()))
    return r


def main(exe):
    cwd = tempfile.mkdtemp(prefix="bacsim_cli_help_")
    try:
        return checks(exe, cwd)
    finally:
        shutil.rmtree(cwd, ignore_errors=True)


def run_on_terminal(exe, args, cwd):
    """Runs bacsim with stderr on a pseudo-terminal (progress shows); returns (status, stdout, stderr)."""
    master, slave = pty.openpty()
    chunks = []

    def drain():
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # EIO: the terminal's last writer closed it
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=drain)
    reader.start()
    try:
        r = subprocess.run([exe] + args, stdout=subprocess.PIPE, stderr=slave, cwd=cwd, timeout=600)
    finally:
        os.close(slave)
        reader.join(timeout=30)
        os.close(master)
    return r.returncode, r.stdout.decode(errors="replace"), b"".join(chunks).decode(errors="replace")


def run_output(exe, cwd):
    scenario = os.path.join(cwd, "small.yaml")
    with open(scenario, "w") as f:
        f.write(three_imu_scenario("{tracks: 2, aided_s: 1.0, open_loop_s: 0.5, calibration_s: 20.0, bac_window: 10}"))
    out = os.path.join(cwd, "small_run")
    code, stdout, stderr = run_on_terminal(exe, ["run", scenario, "--out", out, "--threads", "2"], cwd)
    check(code == 0, "small run: exit 0, got %d: %s" % (code, stderr.strip()[-500:]))
    check("Holm-adjusted Wilcoxon p" in stdout, "the headline's header: %s" % stdout)
    rows = [l for l in stdout.splitlines() if l.startswith("  bac ")]
    check(len(rows) == 1 and re.search(r"\] p (0|1|[0-9.e-]+|\(not tested\))(  |$)", rows[0]),
          "BAC's headline row prints a p after each CI: %s" % rows)
    check(stdout.count("report.html") == 1, "the report's path printed once: %s" % stdout)
    check(stdout.find("report.html") > stdout.find("improvement over AVE"), "the report's path comes last: %s" % stdout)
    check("the 20 s calibration track" in stderr and "20.000000" not in stderr,
          "stage A's duration printed as '20 s': %s" % stderr[:400])


def checks(exe, cwd):
    bare = run(exe, [], cwd)
    check(bare.returncode == 0, "bare bacsim: exit 0 (it prints the help), got %d: %s"
          % (bare.returncode, bare.stderr.strip()))
    subs = subcommands(bare.stdout)
    check(len(subs) >= 7 and "run" in subs and "compare" in subs, "bare bacsim lists the subcommands: %s" % subs)
    top = check_help(exe, [], "bacsim", cwd)
    check(subcommands(top) == subs, "bare bacsim prints what bacsim --help prints")
    for sub in subs:
        check_help(exe, [sub], "bacsim " + sub, cwd)

    # Did you mean: subcommands, options, scenario names.
    expect_usage(exe, ["rnu", "paper"], ["bacsim: error: unknown subcommand 'rnu'; did you mean 'run'?",
                                         "(one of: run"], cwd)
    expect_usage(exe, ["sumarize", "x"], ["did you mean 'summarize'?"], cwd)
    r = expect_usage(exe, ["frobnicate"], ["unknown subcommand 'frobnicate' (one of:"], cwd)
    check("did you mean" not in r.stderr, "nothing is suggested for a word unlike any subcommand: %s" % r.stderr)
    out = os.path.join(cwd, "never_written")
    expect_usage(exe, ["run", "paper", "--out", out, "--trakcs", "3"],
                 ["bacsim run: error:", "unknown option --trakcs (did you mean --tracks?)"], cwd)
    expect_usage(exe, ["simulate", "paper", "--out", out, "--calibraton"],
                 ["bacsim simulate: error:", "unknown option --calibraton (did you mean --calibration?)"], cwd)
    expect_usage(exe, ["compare", cwd, cwd, "--bootstrp=500"],
                 ["unknown option --bootstrp (did you mean --bootstrap?)"], cwd)
    for sub in ("run", "simulate", "noise", "sweep"):
        if sub not in subs:
            continue
        extra = {"noise": ["--imu", "0", "--seconds", "1", "--out", out + ".csv"],
                 "sweep": ["--out", out, "--set", "protocol.bac_window=10,20"]}.get(sub, ["--out", out])
        r = expect_usage(exe, [sub, "papr"] + extra,
                         ["bacsim %s: error:" % sub, "unknown scenario 'papr'; did you mean 'paper'?",
                          "shipped: failing-axis, fast-systematic, paper, paper-2imu, white"], cwd)
    r = expect_usage(exe, ["run", "zzzzzz", "--out", out],
                     ["unknown scenario 'zzzzzz' (no file zzzzzz, no ", "/scenarios/zzzzzz.yaml; shipped: "], cwd)
    check("did you mean" not in r.stderr, "no suggestion for a name unlike any scenario: %s" % r.stderr)
    # A path that does not exist is a missing input file (exit 1), not a name.
    r = run(exe, ["run", os.path.join(cwd, "no_such.yaml"), "--out", out], cwd)
    check(r.returncode == 1 and "no scenario" in r.stderr, "a missing scenario file: exit 1, named: %d %s"
          % (r.returncode, r.stderr.strip()))
    check(not os.path.exists(out) and not os.path.exists(out + ".csv"), "nothing written by refused commands")
    run_output(exe, cwd)
    return finish()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: test_cli_help.py BACSIM_EXE")
    sys.exit(main(sys.argv[1]))
