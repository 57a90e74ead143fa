#!/usr/bin/env python3
"""CTest check of experiments/report/make_report.py on a synthetic result folder:

    test_make_report.py MAKE_REPORT_PY FIXTURE_DIR

The fixture folder is written by make_results_fixture (bacsim's own writers). Checks that every
output exists and is non-trivial, that report.html holds the table values of summary.json
(formatted here independently), and that broken inputs fail with a message naming the file."""

import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


# The pixel size of each figure (figsize x 80 dpi in make_report.py).
PNG_SIZES = {"fig_improvement": (960, 400), "fig_errors": (960, 400), "fig_paired": (960, 368),
             "fig_axis_usage": (800, 304), "fig_axis_choice": (880, 368),
             "fig_typical_track": (880, 520)}


def png_problem(data, size):
    """Why data is not a valid PNG of size (w, h) that decodes to a full image, or ''."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return "no PNG signature"
    pos, chunks = 8, []
    while pos + 12 <= len(data):
        n, tag = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])[0] != zlib.crc32(tag + body):
            return "bad CRC in chunk %r" % tag
        chunks.append((tag, body))
        pos += 12 + n
    if not chunks or chunks[0][0] != b"IHDR" or chunks[-1][0] != b"IEND":
        return "chunks %s" % [t for t, _ in chunks]
    w, h, depth, ctype = struct.unpack(">IIBB", chunks[0][1][:10])
    if (w, h) != size:
        return "%d x %d pixels, expected %d x %d" % (w, h, size[0], size[1])
    channels = {2: 3, 6: 4}.get(ctype)
    if depth != 8 or channels is None:
        return "bit depth %d, colour type %d" % (depth, ctype)
    raw = zlib.decompress(b"".join(b for t, b in chunks if t == b"IDAT"))
    if len(raw) != h * (1 + channels * w):
        return "%d bytes of image data, expected %d" % (len(raw), h * (1 + channels * w))
    return ""


def run(script, folder):
    return subprocess.run([sys.executable, script, folder], capture_output=True, text=True,
                          timeout=240)


def main(script, fixture):
    work = tempfile.mkdtemp(prefix="bacsim_report_test_")
    try:
        good = os.path.join(work, "good")
        shutil.copytree(fixture, good)
        r = run(script, good)
        check(r.returncode == 0, "make_report exit status %d: %s" % (r.returncode, r.stderr))

        for name in ("fig_improvement", "fig_errors", "fig_paired", "fig_axis_usage", "fig_axis_choice",
                     "fig_typical_track"):
            png = os.path.join(good, name + ".png")
            check(os.path.isfile(png) and os.path.getsize(png) > 10000, name + ".png written")
            if os.path.isfile(png):
                with open(png, "rb") as f:
                    problem = png_problem(f.read(), PNG_SIZES[name])
                check(not problem, "%s.png is a PNG of %d x %d pixels: %s"
                      % ((name,) + PNG_SIZES[name] + (problem,)))
            check(name + ".png" in open(os.path.join(good, "report.html"), encoding="utf-8").read()
                  if os.path.isfile(os.path.join(good, "report.html")) else False, name + " on the page")
        for name in ("report.md", "report.html"):
            check(os.path.isfile(os.path.join(good, name)), name + " written")

        # The same folder gives the same files, byte for byte (the paired plot's jitter is seeded).
        again = os.path.join(work, "again")
        shutil.copytree(fixture, again)
        r = run(script, again)
        check(r.returncode == 0, "second make_report exit status %d: %s" % (r.returncode, r.stderr))
        for name in sorted(os.listdir(good)):
            if not (name.startswith("fig_") or name.startswith("report.")):
                continue
            with open(os.path.join(good, name), "rb") as a:
                first = a.read()
            path = os.path.join(again, name)
            second = open(path, "rb").read() if os.path.isfile(path) else b""
            check(first == second, name + " is the same from a second run")
        with open(os.path.join(good, "report.html"), encoding="utf-8") as f:
            page = f.read()
        with open(os.path.join(good, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f)

        # Every tested method's row at every report horizon: improvement, CI, Holm p, verdict.
        rows = 0
        for m in summary["methods"]:
            if m["is_baseline"]:
                continue
            for h in m["horizons"]:
                if h["horizon_s"] not in summary["report_horizons_s"]:
                    continue
                ci = h["improvement_ci"]
                p = h["p_holm"]
                p_text = ("%.3f" % p) if p >= 0.001 else ("%.1e" % p)
                cells = ["<td>%.4g</td>" % h["horizon_s"],
                         "<td>%.1f</td>" % h["improvement_pct"],
                         "<td>[%.1f, %.1f]</td>" % (ci["lo"], ci["hi"]),
                         "<td>%s</td>" % p_text,
                         "<td>%s</td>" % h["verdict"]]
                row_start = page.find("<td>%s</td><td>%.4g</td>" % (
                    {"bac": "BAC", "bac2": "BAC-2", "oracle": "Oracle BAC"}.get(
                        m["method"], "IMU" + m["method"][3:]), h["horizon_s"]))
                check(row_start >= 0, "row of %s at %g s in report.html" % (m["method"],
                                                                            h["horizon_s"]))
                row = page[row_start:page.find("</tr>", row_start)]
                for cell in cells:
                    check(cell in row, "%s at %g s: %s in %s" % (m["method"], h["horizon_s"],
                                                                 cell, row))
                rows += 1
        check(rows == 5 * 4, "20 table rows checked, got %d" % rows)
        bac = next(m for m in summary["methods"] if m["method"] == "bac")
        check(bac["better_up_to_s"] == 1.5, "fixture: BAC better up to 1.5 s")
        check("BAC is significantly better than AVE at " in page and "up to 1.5 s" in page,
              "BAC's verdict sentence in report.html")
        check(page.count("<li><strong>") == 5, "one verdict sentence per tested method")
        check("camera lost the screen, 12 frames" in page, "exclusion reason in report.html")
        check("fig_typical_track.png" in page, "typical track figure referenced")
        check("agreement" in page.lower(), "agreement reported")

        # A series of tracks.csv in two parts (valid, unusual): read by the checked reader, the
        # same report.
        split = os.path.join(work, "split_series")
        shutil.copytree(fixture, split)
        with open(os.path.join(split, "tracks.csv"), encoding="utf-8") as f:
            lines = f.read().split("\n")
        first = [k for k, line in enumerate(lines) if line.startswith("0,ave,")]
        second = [k for k, line in enumerate(lines) if line.startswith("0,bac,")]
        check(len(first) > 2 and second, "fixture: series 0/ave and 0/bac in tracks.csv")
        if len(first) > 2 and second:
            half = first[len(first) // 2:]
            moved = [lines[k] for k in half]
            rest = [line for k, line in enumerate(lines) if k not in set(half)]
            at = rest.index(lines[second[-1]]) + 1
            with open(os.path.join(split, "tracks.csv"), "w", encoding="utf-8") as f:
                f.write("\n".join(rest[:at] + moved + rest[at:]))
            r = run(script, split)
            check(r.returncode == 0, "split series: exit status %d: %s" % (r.returncode, r.stderr))
            same = [open(os.path.join(d, "report.md"), encoding="utf-8").read()
                    if os.path.isfile(os.path.join(d, "report.md")) else None for d in (good, split)]
            check(same[0] is not None and same[0] == same[1],
                  "split series: the same report.md as the file in order")

        # A withheld verdict (failed stage A) is the headline; no "significantly better" claim.
        withheld = os.path.join(work, "withheld")
        shutil.copytree(fixture, withheld)
        with open(os.path.join(withheld, "summary.json"), encoding="utf-8") as f:
            s = json.load(f)
        s["verdict_withheld"] = ["stage A failed: imu1: R_m_i is 173 deg from the truth"]
        for m in s["methods"]:
            m["better_up_to_s"] = None
            for h in m["horizons"]:
                if h.get("tested") and not m["is_baseline"]:
                    h["verdict"] = "no verdict"
        with open(os.path.join(withheld, "summary.json"), "w", encoding="utf-8") as f:
            json.dump(s, f)
        r = run(script, withheld)
        check(r.returncode == 0, "withheld: exit status %d: %s" % (r.returncode, r.stderr))
        with open(os.path.join(withheld, "report.html"), encoding="utf-8") as f:
            page = f.read()
        check("no verdict: stage A failed: imu1: R_m_i is 173 deg from the truth." in page,
              "withheld verdict is the headline")
        check("significantly better than" not in page, "no verdict claimed when withheld")

        # Broken inputs: a clear error naming the file (and line), never a traceback.
        def broken(name, mutate, expect):
            folder = os.path.join(work, name)
            shutil.copytree(fixture, folder)
            mutate(folder)
            r = run(script, folder)
            check(r.returncode == 2, "%s: exit status 2, got %d" % (name, r.returncode))
            check(expect in r.stderr and "Traceback" not in r.stderr,
                  "%s: stderr names '%s': %s" % (name, expect, r.stderr.strip()))

        def replace_line(path, lineno, text):
            with open(path, encoding="utf-8") as f:
                lines = f.read().split("\n")
            lines[lineno - 1] = text
            with open(path, "w", encoding="utf-8") as f:
                f.write("\n".join(lines))

        broken("missing_axis", lambda d: os.remove(os.path.join(d, "axis_choice.csv")),
               "axis_choice.csv: missing")
        broken("missing_summary", lambda d: os.remove(os.path.join(d, "summary.json")),
               "summary.json: missing")
        broken("bad_number", lambda d: replace_line(os.path.join(d, "tracks.csv"), 5,
                                                    "0,ave,0.2,zero,"),
               "tracks.csv:5: column angle_rad: 'zero' is not a number")
        broken("bad_json", lambda d: replace_line(os.path.join(d, "summary.json"), 3,
                                                  "  \"metadata\" {"),
               "summary.json:3: malformed JSON")
        broken("bad_header", lambda d: replace_line(os.path.join(d, "typical_track.csv"), 1,
                                                    "time,phase,series,value"),
               "typical_track.csv:1: header")
        broken("other_run", lambda d: replace_line(os.path.join(d, "tracks.csv"), 22,
                                                   "0,ave,1,0.5,"),
               "disagrees with summary.json")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all report checks passed")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: test_make_report.py MAKE_REPORT_PY FIXTURE_DIR")
    sys.exit(main(sys.argv[1], sys.argv[2]))
