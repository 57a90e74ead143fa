#!/usr/bin/env python3
"""CTest check that the example of every subcommand's --help works as written:

    test_cli_examples.py BACSIM_EXE

The examples are read from `bacsim SUBCOMMAND --help` ("Example:", then "  bacsim ..." lines,
"  with FILE:" followed by the file's lines indented by four), and run in one empty folder in the
order a person would (simulate first: the others read its output); each must exit 0. compare's
second run folder is a copy of the first (the same code: every cell identical)."""

import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_util import check, finish, run  # noqa: E402

ORDER = ["simulate", "calibrate", "fuse", "export-kalibr", "sync", "evaluate", "sessions", "noise", "run", "summarize",
         "power", "compare", "sweep"]


def example(exe, sub, cwd):
    """(argument list, {file: text}) of the subcommand's example."""
    text = run(exe, [sub, "--help"], cwd).stdout.split("Example:\n", 1)
    check(len(text) == 2, "%s --help has an example" % sub)
    args, files, current = None, {}, None
    for line in (text[1] if len(text) == 2 else "").splitlines():
        if line.startswith("  bacsim ") and args is None:
            args = line.split()[1:]
        elif line.startswith("  with ") and line.endswith(":"):
            current = line[len("  with "):-1]
            files[current] = ""
        elif current and line.startswith("    "):
            files[current] += line[4:] + "\n"
    return args, files


def main(exe):
    work = tempfile.mkdtemp(prefix="bacsim_cli_examples_")
    try:
        listed = run(exe, ["--help"], work).stdout.split("Subcommands:\n", 1)[-1].split("\n\n")[0]
        names = sorted(l.split()[0] for l in listed.splitlines() if l.startswith("  ") and l[2] != " ")
        check(names == sorted(ORDER), "every subcommand has its example run here: %s vs %s" % (names, sorted(ORDER)))
        for sub in ORDER:
            args, files = example(exe, sub, work)
            if not args:
                check(False, "%s: no example command found" % sub)
                continue
            check(args[0] == sub, "%s: the example runs %s" % (sub, args[0]))
            for name, content in files.items():
                with open(os.path.join(work, name), "w") as f:
                    f.write(content)
            if sub == "compare" and os.path.isdir(os.path.join(work, args[1])):
                shutil.copytree(os.path.join(work, args[1]), os.path.join(work, args[2]))
            r = run(exe, args + (["--threads", "2"] if sub in ("run", "sweep") else []), work)
            check(r.returncode == 0, "example of %s: bacsim %s: exit %d: %s"
                  % (sub, " ".join(args), r.returncode, r.stderr.strip()[-800:]))
            print("ok: bacsim %s" % " ".join(args))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: test_cli_examples.py BACSIM_EXE")
    sys.exit(main(sys.argv[1]))
