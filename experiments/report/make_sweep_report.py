#!/usr/bin/env python3
"""A figure and a readable table from a bacsim sweep folder (bacsim sweep).

    make_sweep_report.py SWEEP_DIR

Reads SWEEP_DIR/sweep.json (the grid) and sweep.csv (one row per point x method x report
horizon); writes fig_sweep.png/.svg, sweep.md and sweep.html into SWEEP_DIR.
(keys given one value are constants and do not count as swept)
  one swept key:  BAC's improvement over AVE at 0.5, 1 and 2 s against the value, 95% CI bars
  two keys:       a heat map of BAC's improvement at 1 s, significant cells marked
                  (+ better, - worse, Holm-adjusted)
  more keys:      BAC's improvement at 1 s per point, CI bars
Needs numpy and matplotlib (Debian: python3-numpy, python3-matplotlib). Exits with status 2 and
a message naming the file (and line) on missing or malformed input.
"""

import csv
import html
import json
import math
import os
import sys


class SweepReportError(Exception):
    """Bad input: the message names the file and, where it can, the line."""


try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    # Fixed ids inside the SVGs (they are random otherwise): the same folder gives the same files.
    matplotlib.rcParams["svg.hashsalt"] = "bacsim"
    import matplotlib.pyplot as plt
except ImportError as exc:  # pragma: no cover - depends on the machine
    sys.stderr.write("make_sweep_report: error: %s; needs numpy and matplotlib (Debian: apt-get install "
                     "python3-numpy python3-matplotlib; try /usr/bin/python3)\n" % exc)
    sys.exit(2)

FIXED_COLUMNS = ("method", "horizon_s", "mean_rad", "baseline_mean_rad", "improvement_pct", "ci_lo", "ci_hi",
                 "p_holm", "verdict", "better_up_to_s", "agreement_all_axes", "tracks_included")
NUMERIC = ("horizon_s", "mean_rad", "baseline_mean_rad", "improvement_pct", "ci_lo", "ci_hi", "p_holm",
           "better_up_to_s", "agreement_all_axes")
LINE_HORIZONS = (0.5, 1.0, 2.0)
MAP_HORIZON = 1.0


def load(sweep_dir):
    json_path = os.path.join(sweep_dir, "sweep.json")
    csv_path = os.path.join(sweep_dir, "sweep.csv")
    try:
        with open(json_path, encoding="utf-8") as f:
            grid = json.load(f)
    except OSError as exc:
        raise SweepReportError("%s: cannot read: %s" % (json_path, exc.strerror))
    except json.JSONDecodeError as exc:
        raise SweepReportError("%s:%d: malformed JSON: %s" % (json_path, exc.lineno, exc.msg))
    if grid.get("format") != "bacsim-sweep":
        raise SweepReportError("%s: not a bacsim sweep (format %r)" % (json_path, grid.get("format")))
    try:
        keys = [a["key"] for a in grid["axes"]]
        values = [list(a["values"]) for a in grid["axes"]]
        points = grid["points"]
    except (KeyError, TypeError) as exc:
        raise SweepReportError("%s: missing %s" % (json_path, exc))
    header = ["point"] + keys + list(FIXED_COLUMNS)
    rows = []
    try:
        with open(csv_path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            first = next(reader, None)
            if first != header:
                raise SweepReportError("%s:1: header %r, expected %r" % (csv_path, first, header))
            for lineno, rec in enumerate(reader, start=2):
                if len(rec) != len(header):
                    raise SweepReportError("%s:%d: %d fields, expected %d" % (csv_path, lineno, len(rec), len(header)))
                row = dict(zip(header, rec))
                try:
                    row["point"] = int(row["point"])
                    row["tracks_included"] = int(row["tracks_included"])
                    for c in NUMERIC:
                        row[c] = float(row[c])
                except ValueError as exc:
                    raise SweepReportError("%s:%d: %s" % (csv_path, lineno, exc))
                row["line"] = lineno
                rows.append(row)
    except OSError as exc:
        raise SweepReportError("%s: cannot read: %s" % (csv_path, exc.strerror))
    return grid, keys, values, points, rows


def find(rows, point, method, horizon):
    for r in rows:
        if r["point"] == point and r["method"] == method and abs(r["horizon_s"] - horizon) < 1e-9:
            return r
    return None


def as_numbers(vals):
    try:
        return [float(v) for v in vals]
    except ValueError:
        return None


def fmt(v, digits=1, sign=True):
    if v is None or not math.isfinite(v):
        return "n/a"
    return ("%+.*f" if sign else "%.*f") % (digits, v)


def mark(verdict):
    return {"better": "+", "worse": "-"}.get(verdict, "")


# A verdict in words, as the table shows it (never a bare symbol).
VERDICT_WORDS = {"better": "better", "worse": "worse", "no significant difference": "no difference",
                 "too few tracks for a verdict": "too few tracks", "no verdict": "withheld",
                 "point failed": "withheld"}


def verdict_word(verdict):
    return VERDICT_WORDS.get(verdict, verdict or "not tested")


def withheld_reason(p):
    """Why a point gives no verdict ('' when it gives one): it failed, or its verdict is withheld."""
    if p.get("failure"):
        return "the point failed: " + p["failure"]
    if p.get("verdict_withheld"):
        return "; ".join(p["verdict_withheld"])
    return ""


def save(fig, out_dir, name):
    fig.savefig(os.path.join(out_dir, name + ".png"), dpi=130)
    fig.savefig(os.path.join(out_dir, name + ".svg"), metadata={"Date": None})
    plt.close(fig)


def point_index(points, keys, combo):
    for p in points:
        if all(p["values"][k] == v for k, v in zip(keys, combo)):
            return p["index"]
    return None


def fig_one_key(keys, values, points, rows, out_dir):
    key, vals = keys[0], values[0]
    nums = as_numbers(vals)
    x = nums if nums is not None else list(range(len(vals)))
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    width = (max(x) - min(x)) if len(x) > 1 and nums is not None else 1.0
    for j, h in enumerate(LINE_HORIZONS):
        xs, ys, lo, hi, sig = [], [], [], [], []
        for v, xv in zip(vals, x):
            r = find(rows, point_index(points, keys, [v]), "bac", h)
            if r is None or not math.isfinite(r["improvement_pct"]):
                continue
            shift = (j - 1) * 0.012 * width if nums is not None else (j - 1) * 0.1
            xs.append(xv + shift)
            ys.append(r["improvement_pct"])
            lo.append(r["improvement_pct"] - r["ci_lo"] if math.isfinite(r["ci_lo"]) else 0.0)
            hi.append(r["ci_hi"] - r["improvement_pct"] if math.isfinite(r["ci_hi"]) else 0.0)
            sig.append(r["verdict"] in ("better", "worse"))
        if not xs:
            continue
        line = ax.errorbar(xs, ys, yerr=[lo, hi], marker="o", capsize=3, label="h = %g s" % h)
        color = line[0].get_color()
        ax.scatter([a for a, s in zip(xs, sig) if s], [b for b, s in zip(ys, sig) if s], s=90,
                   facecolors="none", edgecolors=color, linewidths=1.5)
    ax.axhline(0.0, color="0.4", lw=0.8)
    if nums is None:
        ax.set_xticks(x)
        ax.set_xticklabels(vals)
    elif min(x) > 0 and max(x) / min(x) >= 20:
        ax.set_xscale("log")
    ax.set_xlabel(key)
    ax.set_ylabel("BAC improvement over AVE [%]")
    ax.set_title("BAC vs AVE (95% CI; circled: Holm-significant)")
    ax.legend()
    fig.tight_layout()
    save(fig, out_dir, "fig_sweep")


def fig_heat_map(keys, values, points, rows, out_dir, title_extra=""):
    ky, kx = keys[0], keys[1]
    vy, vx = values[0], values[1]
    z = np.full((len(vy), len(vx)), np.nan)
    marks = [["" for _ in vx] for _ in vy]
    for i, a in enumerate(vy):
        for j, b in enumerate(vx):
            r = find(rows, point_index(points, keys[:2], [a, b]), "bac", MAP_HORIZON)
            if r is not None:
                z[i, j] = r["improvement_pct"]
                marks[i][j] = mark(r["verdict"])
    lim = np.nanmax(np.abs(z)) if np.isfinite(z).any() else 1.0
    lim = lim if lim > 0 else 1.0
    fig, ax = plt.subplots(figsize=(1.3 * len(vx) + 3.0, 0.8 * len(vy) + 2.2))
    im = ax.imshow(z, cmap="RdBu", vmin=-lim, vmax=lim, origin="lower", aspect="auto")
    for i in range(len(vy)):
        for j in range(len(vx)):
            idx = point_index(points, keys[:2], [vy[i], vx[j]])
            failed = idx is not None and withheld_reason(points[idx])
            text = ("withheld" if failed else "n/a") if not np.isfinite(z[i, j]) else \
                "%+.1f%s" % (z[i, j], marks[i][j] and " " + marks[i][j])
            dark = np.isfinite(z[i, j]) and abs(z[i, j]) > 0.6 * lim
            ax.text(j, i, text, ha="center", va="center", fontsize=9, color="white" if dark else "black",
                    fontweight="bold" if marks[i][j] else "normal")
    ax.set_xticks(range(len(vx)))
    ax.set_xticklabels(vx)
    ax.set_yticks(range(len(vy)))
    ax.set_yticklabels(vy)
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    fig.colorbar(im, ax=ax, label="BAC improvement over AVE at %g s [%%]" % MAP_HORIZON)
    ax.set_title("BAC vs AVE at %g s (bold +/-: Holm-significant better/worse)%s" % (MAP_HORIZON, title_extra))
    fig.tight_layout()
    save(fig, out_dir, "fig_sweep")


def fig_points(points, rows, out_dir):
    fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * len(points) + 2), 4.2))
    for p in points:
        r = find(rows, p["index"], "bac", MAP_HORIZON)
        if r is None or not math.isfinite(r["improvement_pct"]):
            continue
        lo = r["improvement_pct"] - r["ci_lo"] if math.isfinite(r["ci_lo"]) else 0.0
        hi = r["ci_hi"] - r["improvement_pct"] if math.isfinite(r["ci_hi"]) else 0.0
        color = {"better": "tab:blue", "worse": "tab:red"}.get(r["verdict"], "0.5")
        ax.errorbar([p["index"]], [r["improvement_pct"]], yerr=[[lo], [hi]], marker="o", color=color, capsize=3)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xlabel("point (see sweep.md)")
    ax.set_ylabel("BAC improvement over AVE at %g s [%%]" % MAP_HORIZON)
    ax.set_title("BAC vs AVE per point (blue: better, red: worse, grey: no significant difference)")
    fig.tight_layout()
    save(fig, out_dir, "fig_sweep")


def join_h(hs):
    return ", ".join("%g" % h for h in hs) + " s"


def verdict_summary(by):
    """The verdicts of one point over its report horizons, in words."""
    parts = []
    for verdict in ("better", "worse", "no significant difference", "too few tracks for a verdict", "no verdict"):
        if by.get(verdict):
            parts.append("%s at %s" % (verdict_word(verdict), join_h(by[verdict])))
    return "; ".join(parts) or "n/a"


def table(keys, points, rows):
    """Header and rows of the report's table: per point BAC at each report horizon, every verdict
    in words; a point without a verdict says withheld and why."""
    horizons = sorted({r["horizon_s"] for r in rows if r["method"] == "bac"})
    head = ["point"] + keys + ["BAC %g s [%%] (95%% CI), verdict" % h for h in horizons] + \
        ["verdicts", "better up to [s]", "BAC-oracle agreement", "tracks", "time [s]"]
    body = []
    for p in points:
        cells = [str(p["index"])] + [p["values"][k] for k in keys]
        why = withheld_reason(p)
        if p.get("failure"):
            cells += ["withheld"] * len(horizons)
            cells += ["withheld: " + why, "n/a", "n/a", "0", fmt(p.get("time_s"), 1, False)]
            body.append(cells)
            continue
        by, up_to, agree, tracks = {}, None, None, None
        for h in horizons:
            r = find(rows, p["index"], "bac", h)
            if r is None:
                cells.append("n/a")
                continue
            cells.append("%s [%s, %s] %s" % (fmt(r["improvement_pct"]), fmt(r["ci_lo"]), fmt(r["ci_hi"]),
                                             verdict_word(r["verdict"])))
            by.setdefault(r["verdict"], []).append(h)
            up_to, agree, tracks = r["better_up_to_s"], r["agreement_all_axes"], r["tracks_included"]
        summary = ("withheld: " + why) if why else verdict_summary(by)
        cells += [summary, fmt(up_to, 2, False),
                  fmt(agree * 100 if agree is not None else None, 0, False) + " %",
                  str(tracks), fmt(p.get("time_s"), 1, False)]
        body.append(cells)
    return head, body


def withheld_note(points):
    """A sentence on the points without a verdict, or ''."""
    out = [(p, withheld_reason(p)) for p in points if withheld_reason(p)]
    if not out:
        return ""
    return ("%d of %d points give no verdict and are withheld (no figure value): %s." %
            (len(out), len(points), "; ".join("point %d (%s): %s" % (p["index"], p.get("name", ""), why)
                                              for p, why in out)))


def render_md(title, intro, head, body, note=""):
    out = ["# " + title, "", intro, ""] + (["**" + note + "**", ""] if note else []) + ["![sweep](fig_sweep.png)", "",
           "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    return "\n".join(out) + "\n"


def render_html(title, intro, head, body, note=""):
    e = html.escape
    out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
           "<title>%s</title>" % e(title),
           "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
           "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 8px}"
           "td{text-align:right}</style></head><body>",
           "<h1>%s</h1>" % e(title), "<p>%s</p>" % e(intro)] + \
        (["<p class=\"withheld\"><strong>%s</strong></p>" % e(note)] if note else []) + \
        ["<img src=\"fig_sweep.svg\" alt=\"sweep\">",
           "<table><tr>" + "".join("<th>%s</th>" % e(h) for h in head) + "</tr>"]
    out += ["<tr>" + "".join("<td>%s</td>" % e(c) for c in row) + "</tr>" for row in body]
    out.append("</table></body></html>")
    return "\n".join(out) + "\n"


def write_atomically(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def make_sweep_report(sweep_dir):
    grid, keys, values, points, rows = load(sweep_dir)
    # Keys given a single value are constants of the sweep; the figure is over the others.
    varied = [i for i, v in enumerate(values) if len(v) > 1] or [0]
    vkeys, vvalues = [keys[i] for i in varied], [values[i] for i in varied]
    if len(vkeys) == 1:
        fig_one_key(vkeys, vvalues, points, rows, sweep_dir)
    elif len(vkeys) == 2:
        fig_heat_map(vkeys, vvalues, points, rows, sweep_dir)
    else:
        fig_points(points, rows, sweep_dir)
    title = "bacsim sweep: " + os.path.basename(grid.get("scenario", "")) + " over " + " x ".join(keys)
    intro = ("BAC's improvement over AVE, 100 (1 - mean err_BAC / mean err_AVE), per point of the grid, "
             "with its 95% bootstrap CI. The verdict at each report horizon, in words: better or worse "
             "(significantly, Wilcoxon signed-rank, Holm-adjusted over the horizons), no difference (not "
             "significant), too few tracks (too few for any test to be significant), withheld (the point "
             "failed, e.g. its stage A, or a suspect stage withholds its verdict; the reason is given). "
             "Every point's own results are in points/<point>/.")
    head, body = table(keys, points, rows)
    note = withheld_note(points)
    write_atomically(os.path.join(sweep_dir, "sweep.md"), render_md(title, intro, head, body, note))
    write_atomically(os.path.join(sweep_dir, "sweep.html"), render_html(title, intro, head, body, note))


def main(argv):
    if len(argv) != 2:
        sys.stderr.write("usage: make_sweep_report.py SWEEP_DIR\n")
        return 2
    try:
        make_sweep_report(argv[1])
    except SweepReportError as exc:
        sys.stderr.write("make_sweep_report: error: %s\n" % exc)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
