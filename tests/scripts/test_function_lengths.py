#!/usr/bin/env python3
"""scripts/function_lengths.py on its fixture (fixtures/lengths.cc): it finds exactly the functions
there, with their lengths from signature to closing brace (a 79- and an 81-line function, a
constructor with a braced member initializer, inline methods of a class and of a nested struct, a
template function with a lambda and a local struct inside, a function in extern "C"), and none in
the namespaces, string and raw-string literals, the macro or the initializers; --max decides the
exit status."""

import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "scripts", "function_lengths.py")
FIXTURE = os.path.join(HERE, "fixtures", "lengths.cc")
EXPECTED = {("Short79", 79), ("Long81", 81), ("Widget", 3), ("Inline3", 3), ("Deep4", 4),
            ("WithLambda13", 13), ("CFunction5", 4)}
failures = []


def run(*args):
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)
    return p.returncode, p.stdout.splitlines(), p.stderr


def parse(lines):
    """{(name, length)} from `file:line: name: N lines`."""
    out = set()
    for line in lines:
        _, _, name, length = line.rsplit(":", 3)
        out.add((name.strip(), int(length.split()[0])))
    return out


def check(what, cond):
    if not cond:
        failures.append(what)


rc, lines, _ = run("--all", "--max", "100", FIXTURE)
check("--all finds exactly the fixture's functions: got %s" % sorted(parse(lines)),
      rc == 0 and parse(lines) == EXPECTED)
check("Long81 starts on its signature's line", any(":89: Long81:" in l for l in lines))
rc, lines, err = run("--max", "80", FIXTURE)
check("--max 80: exit 1, only Long81: rc %d, %s" % (rc, lines),
      rc == 1 and parse(lines) == {("Long81", 81)} and "1 function(s) over 80" in err)
rc, lines, _ = run("--max", "81", os.path.join(HERE, "fixtures"))
check("--max 81 on the folder: exit 0, nothing printed: rc %d, %s" % (rc, lines), rc == 0 and not lines)
rc, lines, _ = run("--max", "78", os.path.join(HERE, "fixtures"))
check("--max 78 on the folder: Short79 and Long81: %s" % lines,
      rc == 1 and parse(lines) == {("Short79", 79), ("Long81", 81)})
rc, _, err = run("--max", "80", os.path.join(HERE, "no_such_folder"))
check("a missing folder is a usage error naming it: rc %d, %s" % (rc, err),
      rc == 2 and "no_such_folder" in err)

for f in failures:
    print("FAIL:", f)
print("%d checks failed" % len(failures) if failures else "all checks passed")
sys.exit(1 if failures else 0)
