#!/usr/bin/env python3
"""The report's verdict sentence per method agrees with the per-horizon verdicts of the table:

    test_verdict_sentences.py MAKE_REPORT_PY

Feeds method summaries with known per-horizon outcomes (all better, all worse, none, mixed, too
few tracks, withheld) to make_report.verdict_sentence and checks the exact sentences; then, for
every assignment of better / worse / no difference to four horizons, that the counts and horizons
the sentence names are those of the verdicts."""

import importlib.util
import itertools
import re
import sys

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


HORIZONS = [0.25, 0.5, 1, 1.5, 2, 2.5, 3, 4, 5]
WORDS = {"b": "better", "w": "worse", "n": "no significant difference",
         "f": "too few tracks for a verdict", "x": "no verdict"}


def method(name, codes, horizons=HORIZONS):
    """A summary's method entry: one tested horizon per code, an untested one in between."""
    hs = []
    for h, c in zip(horizons, codes):
        hs.append({"horizon_s": h, "tested": True, "verdict": WORDS[c]})
        hs.append({"horizon_s": h + 0.05, "tested": False, "verdict": None})
    up = None
    for h, c in zip(horizons, codes):
        if c != "b":
            break
        up = h
    return {"method": name, "is_baseline": False, "better_up_to_s": up, "horizons": hs}


def main(script):
    spec = importlib.util.spec_from_file_location("make_report", script)
    mr = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mr)
    say = mr.verdict_sentence

    cases = [
        (method("bac", "bbbbbbbbb"), (),
         "BAC is significantly better than AVE at every tested horizon (9 of 9, 0.25 s to 5 s)."),
        (method("white_bac", "wwwwwwwww"), (),
         "white_bac is significantly worse than AVE at every tested horizon (9 of 9, 0.25 s to 5 s)."),
        (method("bac", "nnnnnnnnn"), (),
         "BAC is not significantly different from AVE at any of the 9 tested horizons (0.25 s to 5 s)."),
        (method("bac2", "nbbbnnnnn"), (),
         "BAC-2 is significantly better than AVE at 3 of 9 tested horizons (0.5 s to 1.5 s), and not "
         "significantly different at the other 6 (0.25, 2, 2.5, 3, 4, 5 s)."),
        (method("bac", "bbbnnnnww"), (),
         "BAC is significantly better than AVE at 3 of 9 tested horizons (0.25 s to 1 s), significantly "
         "worse at 2 (4, 5 s), and not significantly different at the other 4 (1.5 s to 3 s); better at "
         "every tested horizon from 0.25 s up to 1 s."),
        (method("imu0", "nnnnnnnww"), (),
         "IMU0 is significantly worse than AVE at 2 of 9 tested horizons (4, 5 s), and not significantly "
         "different at the other 7 (0.25 s to 3 s)."),
        (method("bac", "ffff", HORIZONS[:4]), (),
         "BAC: too few tracks for a verdict at any of the 4 tested horizons (0.25 s to 1.5 s)."),
        (method("bac", "bbbbbbbbb"), ("stage A failed: imu1: R_m_i is 173 deg from the truth",),
         "BAC: no verdict, withheld (stage A failed: imu1: R_m_i is 173 deg from the truth)."),
        (method("bac", "xxxx", HORIZONS[:4]), (), "BAC: no verdict at any of the 4 tested horizons."),
        (method("bac", "", []), (), "BAC: no horizon was tested."),
    ]
    for m, withheld, want in cases:
        got = say(m, "AVE", withheld)
        check(got == want, "sentence for %s:\n  got  %s\n  want %s" % (
            "".join(h["verdict"][0] for h in m["horizons"] if h["tested"]), got, want))
    # A withheld verdict never claims a direction.
    got = say(method("bac", "bbbbbbbbb"), "AVE", ("most tracks excluded",))
    check("better" not in got and "worse" not in got and "withheld" in got, "withheld: " + got)

    # Every assignment over four horizons: the sentence names the table's counts and horizons.
    hs4 = HORIZONS[:4]
    for codes in itertools.product("bwn", repeat=4):
        m = method("bac", codes, hs4)
        s = say(m, "AVE")
        n = {c: [h for h, x in zip(hs4, codes) if x == c] for c in "bwn"}
        what = "".join(codes) + ": " + s
        if len(n["b"]) == 4:
            check("better than AVE at every tested horizon (4 of 4" in s, what)
        elif len(n["w"]) == 4:
            check("worse than AVE at every tested horizon (4 of 4" in s, what)
        elif len(n["n"]) == 4:
            check("not significantly different from AVE at any of the 4" in s, what)
        else:
            if n["b"]:
                check(re.search(r"better than AVE at %d of 4 tested" % len(n["b"]), s) is not None, what)
            else:
                check("better" not in s, what)
            if n["w"]:
                check(re.search(r"worse (than AVE )?at %d\b" % len(n["w"]), s) is not None, what)
            else:
                check("worse" not in s, what)
            if n["n"]:
                check("not significantly different at the other %d" % len(n["n"]) in s, what)
            spans = [(float(a), float(b)) for a, b in re.findall(r"([0-9.]+) s to ([0-9.]+) s", s)]
            named = [float(x) for x in re.findall(r"([0-9.]+)(?=,| s)", s)]
            for c in "bwn":
                for h in n[c]:
                    check(h in named or any(a <= h <= b for a, b in spans), what + " (names %g)" % h)
        # up to which horizon: only when better from the first tested horizon on.
        if codes[0] == "b" and 1 < len(n["b"]) < 4:
            up = max(h for k, h in enumerate(hs4) if all(c == "b" for c in codes[:k + 1]))
            check("up to %s s" % mr.fmt_h(up) in s, what)

    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all verdict sentence checks passed")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: test_verdict_sentences.py MAKE_REPORT_PY")
    sys.exit(main(sys.argv[1]))
