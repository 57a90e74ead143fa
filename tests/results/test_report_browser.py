#!/usr/bin/env python3
"""The run report and the sweep page in a real browser (headless Chromium):

    test_report_browser.py CHROMIUM BACSIM MAKE_REPORT_PY FIXTURE_DIR

Draws report.html from the synthetic result folder and sweep.html from a small sweep whose second
point fails its stage A, then loads each in headless Chromium: the DOM after loading (--dump-dom)
must hold the verdict sentences (or the withheld point and why) and every image must have loaded
(naturalWidth > 0, counted by a small script in a copy of the page); the screenshot must have the
window's size and not be blank."""

import html
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cli"))
from cli_util import FRAGILE_STAGE_A_SCENARIO, check, finish  # noqa: E402

WIDTH, HEIGHT = 1200, 1600
COUNT_IMAGES = """<script>
window.addEventListener("load", function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  document.body.setAttribute("data-images-loaded", ok + " of " + imgs.length);
});
</script>
"""
def png_pixels(path):
    """(width, height, rows of bytes) of an 8-bit RGB or RGBA PNG, decoded here (no PIL needed)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, color = struct.unpack(">IIBB", body[:10])
            if depth != 8 or color not in (2, 6):
                raise ValueError("PNG depth %d colour type %d not handled" % (depth, color))
            bpp = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, rows, bpp


def chromium(exe, args, work):
    profile = tempfile.mkdtemp(prefix="profile_", dir=work)
    return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                           "--user-data-dir=" + profile, "--virtual-time-budget=10000"] + args,
                          capture_output=True, text=True, timeout=240)


def in_browser(exe, page, work, what, expect_texts):
    """Loads page (next to its images) in Chromium; checks the DOM and the screenshot."""
    folder = os.path.dirname(page)
    probe = os.path.join(folder, "browser_check.html")
    with open(page, encoding="utf-8") as f:
        text = f.read()
    with open(probe, "w", encoding="utf-8") as f:
        f.write(text.replace("</body>", COUNT_IMAGES + "</body>"))
    url = "file://" + probe
    r = chromium(exe, ["--dump-dom", url], work)
    dom = r.stdout
    check(r.returncode == 0 and "<body" in dom, "%s: chromium --dump-dom exit %d: %s"
          % (what, r.returncode, r.stderr[-1500:]))
    n_img = len(re.findall(r"<img\b", text))
    m = re.search(r'data-images-loaded="(\d+) of (\d+)"', dom)
    check(m is not None and m.group(1) == m.group(2) == str(n_img) and n_img > 0,
          "%s: every image loaded in the browser (%s, %d on the page)" % (what, m and m.group(0), n_img))
    plain = html.unescape(re.sub(r"<[^>]+>", "", dom))
    for t in expect_texts:
        check(t in plain, "%s: the rendered page says %r" % (what, t))

    shot = os.path.join(work, os.path.basename(folder) + "_" + what.replace(" ", "_") + ".png")
    r = chromium(exe, ["--screenshot=" + shot, "--window-size=%d,%d" % (WIDTH, HEIGHT), url], work)
    check(r.returncode == 0 and os.path.isfile(shot), "%s: screenshot written (exit %d): %s"
          % (what, r.returncode, r.stderr[-1500:]))
    if os.path.isfile(shot):
        w, h, rows, bpp = png_pixels(shot)
        check((w, h) == (WIDTH, HEIGHT), "%s: screenshot is %dx%d, expected %dx%d" % (what, w, h, WIDTH, HEIGHT))
        colours = set()
        dark_rows = 0
        for row in rows[::8]:
            px = {row[i:i + 3] for i in range(0, len(row), bpp * 4)}
            colours |= px
            dark_rows += any(sum(p) < 200 for p in px)
        check(len(colours) > 50, "%s: screenshot not blank (%d colours)" % (what, len(colours)))
        check(dark_rows > 20, "%s: screenshot shows text or lines (%d sampled rows with dark pixels)"
              % (what, dark_rows))


def main(exe, bacsim, script, fixture):
    work = tempfile.mkdtemp(prefix="bacsim_browser_")
    try:
        run_dir = os.path.join(work, "run")
        shutil.copytree(fixture, run_dir)
        r = subprocess.run([sys.executable, script, run_dir], capture_output=True, text=True, timeout=240)
        check(r.returncode == 0, "make_report exit %d: %s" % (r.returncode, r.stderr))
        page = os.path.join(run_dir, "report.html")
        with open(page, encoding="utf-8") as f:
            sentences = [html.unescape(s) for s in re.findall(r"<li><strong>(.*?)</strong></li>", f.read())]
        check(len(sentences) == 5, "report.html holds 5 verdict sentences, got %d" % len(sentences))
        in_browser(exe, page, work, "run report", sentences + ["Scenario", "Improvement over AVE"])

        sweep = os.path.join(work, "sweep")
        scen = os.path.join(work, "s.yaml")
        with open(scen, "w", encoding="utf-8") as f:
            f.write(FRAGILE_STAGE_A_SCENARIO)
        r = subprocess.run([bacsim, "sweep", scen, "--out", sweep, "--set", "systematic_scale=0,100", "--quiet",
                            "--threads", "2"], capture_output=True, text=True, timeout=600)
        check(r.returncode == 3, "sweep with a failing point: exit 3, got %d: %s" % (r.returncode, r.stderr[-1500:]))
        page = os.path.join(sweep, "sweep.html")
        check(os.path.isfile(page), "sweep.html written")
        if os.path.isfile(page):
            in_browser(exe, page, work, "sweep page", ["1 of 2 points give no verdict and are withheld",
                                                       "withheld: the point failed: stage A failed",
                                                       "too few tracks at 0.5, 1, 2 s"])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return finish()


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit("usage: test_report_browser.py CHROMIUM BACSIM MAKE_REPORT_PY FIXTURE_DIR")
    sys.exit(main(*sys.argv[1:]))
