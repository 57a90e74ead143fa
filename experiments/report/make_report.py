#!/usr/bin/env python3
"""Figures and a readable report from a bacsim result folder.

    make_report.py OUT_DIR

Reads OUT_DIR/summary.json, tracks.csv, axis_choice.csv, exclusions.csv (optional),
typical_track.csv (optional) and scenario.resolved.yaml (optional); writes fig_improvement,
fig_errors, fig_paired, fig_axis_usage, fig_axis_choice and fig_typical_track (PNG), report.md
and report.html into OUT_DIR. One process, matplotlib loaded once (Agg, no pyplot), every figure
drawn once. Needs the Python standard library, numpy and matplotlib (Debian: python3-numpy,
python3-matplotlib); the scenario table needs python3-yaml (without it the report says so).
Exits with status 2 and a message naming the file (and line) on missing or malformed input.
"""

import gc

# No cyclic garbage collection while numpy and matplotlib are imported (their ~100,000 objects
# would be traversed by collections that find nothing to free); on again after the imports.
gc.disable()

import csv
import html
import io
import json
import math
import os
import struct
import sys
import zlib


class ReportError(Exception):
    """Bad input: the message names the file and, where it can, the line."""


def _fast_matplotlib():
    """Three costs of matplotlib on this kind of script that change nothing in the figures;
    each is skipped only where matplotlib has the names used here, otherwise it stays as it is.

    - Importing matplotlib writes the docstring of every artist class's set() (the list of all
      its properties, matplotlib.artist.kwdoc): about a seventh of the import time here; nobody
      reads those docstrings. kwdoc is replaced during the import only.
    - For the same help text, every artist class made at import (about 100) gets a signature of
      its set() listing all its properties, found by inspecting every method of the class
      (Artist._update_set_signature_and_docstring, ~0.3 ms a class). Skipped during the import:
      set() then has the signature of Artist.set, and does the same (it calls Artist.set).
    - Every glyph of every text is loaded from the font file through Python file reads (a seek
      and a read system call per glyph, ~20 us; several thousand glyphs per report): each font
      file is read once and given to FreeType from memory (the same bytes, the same pixels).
    Returns the function that puts both back."""
    import matplotlib.artist as martist
    from matplotlib import ft2font

    undo = []
    kwdoc = getattr(martist, "kwdoc", None)
    if callable(kwdoc):
        martist.kwdoc = lambda artist: ""
        undo.append(lambda: setattr(martist, "kwdoc", kwdoc))
    artist = getattr(martist, "Artist", None)
    signature = vars(artist).get("_update_set_signature_and_docstring") if artist else None
    if isinstance(signature, classmethod):
        artist._update_set_signature_and_docstring = classmethod(lambda cls: None)
        undo.append(lambda: setattr(artist, "_update_set_signature_and_docstring", signature))

    def restore():
        for u in undo:
            u()
    try:
        base = ft2font.FT2Font
        files = {}

        class FontFromMemory(base):
            def __init__(self, filename, *args, **kwargs):
                if isinstance(filename, (str, bytes, os.PathLike)):
                    data = files.get(filename)
                    if data is None:
                        with open(filename, "rb") as f:
                            data = files[filename] = f.read()
                    filename = io.BytesIO(data)
                super().__init__(filename, *args, **kwargs)

        ft2font.FT2Font = FontFromMemory
    except (AttributeError, TypeError):  # a matplotlib without it, or final: fonts as before
        pass
    return restore


try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    _restore_matplotlib = _fast_matplotlib()
    # Titles at a fixed height above their axes (no x tick labels on top here): matplotlib
    # otherwise measures every axis' tick labels once more to place them.
    matplotlib.rcParams["axes.titley"] = 1.0
    # The light grid of every axes made with the axes (new_figure), not by a call afterwards that
    # goes over the ticks again.
    matplotlib.rcParams["axes.grid"] = True
    matplotlib.rcParams["grid.alpha"] = 0.3
    # Figures made without pyplot (its import and figure manager cost time, and nothing here is
    # interactive): a Figure on an Agg canvas, saved once as PNG.
    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.ticker import AutoLocator, FixedLocator, MaxNLocator
    from matplotlib import offsetbox as _offsetbox
    from matplotlib.markers import MarkerStyle
    _restore_matplotlib()
except ImportError as exc:  # pragma: no cover - depends on the machine
    sys.stderr.write(
        "make_report: error: %s; needs numpy and matplotlib (Debian: apt-get install "
        "python3-numpy python3-matplotlib; a pyenv/venv python3 may lack them, try "
        "/usr/bin/python3)\n" % exc
    )
    sys.exit(2)
gc.freeze()  # what the imports made is kept for good: later collections skip it
# Drawing makes and drops tens of thousands of small objects (artists, transforms, paths): a
# young-generation collection after 20,000 net allocations instead of 700 (the default): about
# 28 times fewer passes over the young objects. Off for good instead cost more than it saved
# (44-track report, 7 interleaved pairs: 0.96 s median against 0.91 s with these thresholds;
# the memory of matplotlib's reference cycles is then never reused).
gc.set_threshold(20000, 20, 100)
gc.enable()

AXES = ("x", "y", "z")
FIGURES = ("fig_improvement", "fig_errors", "fig_paired", "fig_axis_usage", "fig_axis_choice",
           "fig_typical_track")


# ---------------------------------------------------------------------------------------------
# Formatting shared by the Markdown and HTML reports (the CTest check formats the same way).

def label(method):
    fixed = {"bac": "BAC", "bac2": "BAC-2", "ave": "AVE", "oracle": "Oracle BAC"}
    if method in fixed:
        return fixed[method]
    if method.startswith("imu") and method[3:].isdigit():
        return "IMU" + method[3:]
    return method


def fmt_pct(v):
    return "n/a" if v is None or not math.isfinite(v) else "%.1f" % v


def fmt_ci(lo, hi):
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return "n/a"
    return "[%.1f, %.1f]" % (lo, hi)


def fmt_p(p):
    if p is None or not math.isfinite(p):
        return "n/a"
    return "%.3f" % p if p >= 0.001 else "%.1e" % p


def fmt_mrad(rad):
    return "n/a" if rad is None or not math.isfinite(rad) else "%.3g" % (1e3 * rad)


def fmt_s(s):
    return "%g" % s


def fmt_h(s):
    """A horizon in the tables: 4 significant digits (grid horizons such as 0.2515 s)."""
    return "%.4g" % s


def num(v):
    """JSON number or null -> float (NaN for null)."""
    return float("nan") if v is None else float(v)


# ---------------------------------------------------------------------------------------------
# Input

def require(obj, key, where):
    if not isinstance(obj, dict) or key not in obj:
        raise ReportError("%s: missing key '%s'" % (where, key))
    return obj[key]


def load_summary(path):
    if not os.path.isfile(path):
        raise ReportError("%s: missing (is this a bacsim result folder?)" % path)
    try:
        with open(path, encoding="utf-8") as f:
            s = json.load(f)
    except json.JSONDecodeError as exc:
        raise ReportError("%s:%d: malformed JSON: %s" % (path, exc.lineno, exc.msg))
    if not isinstance(s, dict) or s.get("format") != "bacsim-summary":
        raise ReportError("%s: not a bacsim summary (\"format\" is not \"bacsim-summary\")" % path)
    for key in ("metadata", "options", "tracks", "methods", "axis_usage", "agreement",
                "test_horizons_s", "report_horizons_s", "missing_horizons_s"):
        require(s, key, path)
    methods = s["methods"]
    if not isinstance(methods, list) or not methods:
        raise ReportError("%s: 'methods' is empty" % path)
    for i, m in enumerate(methods):
        where = "%s: methods[%d]" % (path, i)
        require(m, "method", where)
        require(m, "is_baseline", where)
        hs = require(m, "horizons", where)
        if not isinstance(hs, list) or not hs:
            raise ReportError("%s.horizons is empty" % where)
        keys = ["horizon_s", "mean_rad", "median_rad", "p95_rad"]
        if not m["is_baseline"]:
            keys += ["improvement_pct", "improvement_ci", "wilcoxon", "tested", "p_holm",
                     "verdict"]
        for k, h in enumerate(hs):
            for key in keys:
                require(h, key, "%s.horizons[%d]" % (where, k))
    if not methods[0]["is_baseline"]:
        raise ReportError("%s: methods[0] is not the baseline" % path)
    for key in ("imus", "bac", "oracle"):
        require(s["axis_usage"], key, path + ": axis_usage")
    return s


def read_csv(path, header, optional=False):
    """Rows of a CSV with an exact header, as (line number, fields)."""
    if not os.path.isfile(path):
        if optional:
            return None
        raise ReportError("%s: missing (is this a bacsim result folder?)" % path)
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        got_header = False
        for fields in reader:
            line = reader.line_num
            if not fields:
                continue
            if not got_header:
                if fields != header:
                    raise ReportError("%s:%d: header is '%s', expected '%s'"
                                      % (path, line, ",".join(fields), ",".join(header)))
                got_header = True
                continue
            if len(fields) != len(header):
                raise ReportError("%s:%d: %d fields, expected %d"
                                  % (path, line, len(fields), len(header)))
            rows.append((line, fields))
        if not got_header:
            raise ReportError("%s: empty file, expected header '%s'" % (path, ",".join(header)))
    return rows


def parse(conv, text, path, line, column):
    try:
        return conv(text)
    except ValueError:
        raise ReportError("%s:%d: column %s: '%s' is not %s"
                          % (path, line, column, text,
                             "an integer" if conv is int else "a number"))


def tracks_header(path):
    """tracks.csv's header: with stage_b_chi2_dof, or the four columns of older folders."""
    try:
        with open(path, encoding="utf-8") as f:
            first = f.readline().rstrip("\r\n")
    except OSError:
        return TRACKS_HEADER
    return TRACKS_HEADER[:4] if first == ",".join(TRACKS_HEADER[:4]) else TRACKS_HEADER


def load_tracks_checked(path):
    """{track: {method: (horizons array, angles array)}}, every line checked (names the line)."""
    data = {}
    for line, fields in read_csv(path, tracks_header(path)):
        track, method, h, a = fields[:4]
        t = parse(int, track, path, line, "track")
        hv = parse(float, h, path, line, "horizon_s")
        av = parse(float, a, path, line, "angle_rad")
        if not method:
            raise ReportError("%s:%d: column method: empty" % (path, line))
        series = data.setdefault(t, {}).setdefault(method, ([], []))
        if series[0] and not hv > series[0][-1]:
            raise ReportError("%s:%d: horizons of track %d, method '%s' are not increasing"
                              % (path, line, t, method))
        series[0].append(hv)
        series[1].append(av)
    return {t: {m: (np.array(h), np.array(a)) for m, (h, a) in ms.items()}
            for t, ms in data.items()}


TRACKS_HEADER = ["track", "method", "horizon_s", "angle_rad", "stage_b_chi2_dof"]


class _Recheck(Exception):
    """The fast reader met something unusual: load_tracks_checked reads the file and names it."""


def load_tracks(path):
    """{track: {method: (horizons array, angles array)}}: read line by line and each series
    converted by numpy as soon as it ends (tracks.csv of a 44-track run is ~40,000 lines, written
    series by series; holding the whole file's lines and fields cost more time, in page faults,
    than parsing them); anything unusual, a series in two parts included, is read again by
    load_tracks_checked, which names the file and line."""
    if not os.path.isfile(path):
        return load_tracks_checked(path)
    out = {}
    key, h, a = None, [], []

    def flush():
        hv = np.array(h, dtype=float)
        av = np.array(a, dtype=float)
        if len(hv) > 1 and not np.all(np.diff(hv) > 0):
            raise _Recheck()
        series = out.setdefault(int(key[0]), {})
        if key[1] in series:
            raise _Recheck()
        series[key[1]] = (hv, av)

    try:
        with open(path, encoding="utf-8") as f:
            header = f.readline().rstrip("\n").split(",")
            if header not in (TRACKS_HEADER, TRACKS_HEADER[:4]):
                raise _Recheck()
            ncols = len(header)
            for line in f:
                if line == "\n":
                    continue
                fields = line.split(",")
                if len(fields) != ncols or not fields[1] or '"' in line:
                    raise _Recheck()
                if key is None or fields[0] != key[0] or fields[1] != key[1]:
                    if key is not None:
                        flush()
                    key, h, a = (fields[0], fields[1]), [], []
                h.append(fields[2])
                a.append(fields[3])
        if key is not None:
            flush()
        return out
    except (_Recheck, ValueError):
        return load_tracks_checked(path)


def load_axis_choice(path):
    """{track: (bac[3], oracle[3], fallback, condition)}."""
    out = {}
    rows = read_csv(path, ["track", "axis", "bac_imu", "oracle_imu", "fallback", "condition"])
    for line, (track, axis, bac, oracle, fallback, cond) in rows:
        t = parse(int, track, path, line, "track")
        if axis not in AXES:
            raise ReportError("%s:%d: column axis: '%s' is not x, y or z" % (path, line, axis))
        if fallback not in ("0", "1"):
            raise ReportError("%s:%d: column fallback: '%s' is not 0 or 1" % (path, line, fallback))
        entry = out.setdefault(t, [[-1] * 3, [-1] * 3, False, float("nan")])
        a = AXES.index(axis)
        entry[0][a] = parse(int, bac, path, line, "bac_imu")
        entry[1][a] = parse(int, oracle, path, line, "oracle_imu")
        entry[2] = fallback == "1"
        entry[3] = float("nan") if cond == "" else parse(float, cond, path, line, "condition")
    return out


def load_typical(path):
    """{phase: {series: (times, values)}} or None when the file is absent."""
    rows = read_csv(path, ["time_s", "phase", "series", "value"], optional=True)
    if rows is None:
        return None
    out = {"aided": {}, "open_loop": {}}
    for line, (t, phase, series, v) in rows:
        if phase not in out:
            raise ReportError("%s:%d: column phase: '%s' is not aided or open_loop"
                              % (path, line, phase))
        ts, vs = out[phase].setdefault(series, ([], []))
        ts.append(parse(float, t, path, line, "time_s"))
        vs.append(parse(float, v, path, line, "value"))
    return out


def load_scenario(path):
    """The resolved scenario as a dict, or (None, why not) when it cannot be shown."""
    if not os.path.isfile(path):
        return None, "%s is not in the folder" % os.path.basename(path)
    try:
        import yaml
    except ImportError:
        return None, "reading %s needs python3-yaml" % os.path.basename(path)
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.load(f, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as exc:
        raise ReportError("%s: malformed YAML: %s" % (path, str(exc).replace("\n", " ")))
    if not isinstance(doc, dict):
        raise ReportError("%s: not a scenario (no mapping at the top)" % path)
    return doc, ""


def check_consistency(summary, tracks, axis_choice, paths):
    """Refuse files from different runs: the summary's means and axis counts must follow from
    tracks.csv and axis_choice.csv. Returns the included tracks and each method's per-track
    errors at the summary's horizons, {method: array (tracks x horizons)}."""
    excluded = {e["track"] for e in summary["tracks"].get("excluded_list", [])}
    included = sorted(t for t in tracks if t not in excluded)
    n_inc = summary["tracks"].get("included")
    if len(included) != n_inc:
        raise ReportError("%s holds %d included tracks but summary.json says %d: files from "
                          "different runs?" % (paths["tracks"], len(included), n_inc))
    values = {}
    for m in summary["methods"]:
        name = m["method"]
        grid = series(m, "horizon_s")
        rows = []
        for t in included:
            if name not in tracks[t]:
                raise ReportError("%s: track %d has no method '%s'" % (paths["tracks"], t, name))
            hs, a = tracks[t][name]
            ks = np.clip(np.searchsorted(hs, grid - 1e-9), 0, max(0, len(hs) - 1))
            bad = np.abs(hs[ks] - grid) > 1e-9 if len(hs) else np.ones(len(grid), dtype=bool)
            if bad.any():
                raise ReportError("%s: track %d, method '%s' has no horizon %g s"
                                  % (paths["tracks"], t, name, grid[int(np.argmax(bad))]))
            rows.append(a[ks])
        values[name] = np.array(rows).reshape(len(included), len(grid))
        for k, h in enumerate(m["horizons"]):
            mean = float(np.mean(values[name][:, k]))
            if not math.isclose(mean, num(h["mean_rad"]), rel_tol=1e-9, abs_tol=1e-15):
                raise ReportError("%s disagrees with summary.json (method '%s' at %g s: mean "
                                  "%.6g vs %.6g rad): files from different runs?"
                                  % (paths["tracks"], name, h["horizon_s"], mean,
                                     num(h["mean_rad"])))
    usage = summary["axis_usage"]
    n_imus = len(usage["imus"])
    for key, idx in (("bac", 0), ("oracle", 1)):
        counts = [[0, 0, 0] for _ in range(n_imus)]
        for t in included:
            if t not in axis_choice:
                continue
            for a in range(3):
                i = axis_choice[t][idx][a]
                if 0 <= i < n_imus:
                    counts[i][a] += 1
                elif i >= n_imus:
                    raise ReportError("%s: track %d chooses IMU index %d of %d"
                                      % (paths["axis_choice"], t, i, n_imus))
        if counts != usage[key]:
            raise ReportError("%s disagrees with summary.json axis_usage.%s: files from "
                              "different runs?" % (paths["axis_choice"], key))
    return included, values


# ---------------------------------------------------------------------------------------------
# Figures: every method has its own colour, line style and marker, so that no line hides another

IMU_COLORS = ["#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]
IMU_MARKERS = ["<", ">", "h", "*", "p", "8", "d"]
OTHER_STYLES = [("#17becf", (0, (5, 1, 1, 1)), "X"), ("#bcbd22", (0, (2, 2)), "d"),
                ("#e377c2", (0, (8, 2)), "p"), ("#8c564b", (0, (1, 2)), "h")]
DPI = 80


def imu_color(method):
    """The colour of IMU k (method "imuk") in every figure."""
    if not is_single_imu(method):
        return "#7f7f7f"
    return IMU_COLORS[int(method[3:]) % len(IMU_COLORS)]


def method_style(method):
    """Line keywords of a method: colour, width, dash pattern and marker, all distinct."""
    styles = {
        "ave": dict(color="black", lw=1.6, ls="-", marker="s"),
        "bac": dict(color="#1f77b4", lw=2.4, ls="-", marker="o"),
        "bac2": dict(color="#ff7f0e", lw=1.8, ls=(0, (6, 2)), marker="^"),
        "oracle": dict(color="#555555", lw=1.4, ls=(0, (1, 1.5)), marker="D"),
        "mse_weighted": dict(color="#2ca02c", lw=1.8, ls="-.", marker="v"),
        "pruned_ave": dict(color="#9467bd", lw=1.8, ls=(0, (3, 1, 1, 1, 1, 1)), marker="P"),
        # The literature's baselines (docs/baselines.md) and online BAC.
        "noise_weighted": dict(color="#8c564b", lw=1.4, ls=(0, (4, 2)), marker="x"),
        "median_axes": dict(color="#e377c2", lw=1.4, ls=(0, (1, 1)), marker="*"),
        "kf_virtual_gyro": dict(color="#17becf", lw=1.8, ls=(0, (5, 1, 1, 1)), marker="X"),
        "bac_online": dict(color="#aec7e8", lw=1.6, ls=(0, (2, 2)), marker="."),
    }
    if method in styles:
        return dict(styles[method])
    if is_single_imu(method):
        k = int(method[3:])
        return dict(color=imu_color(method), lw=1.2, ls=(0, (2, 1)), marker=IMU_MARKERS[k % len(IMU_MARKERS)])
    color, ls, marker = OTHER_STYLES[sum(map(ord, method)) % len(OTHER_STYLES)]
    return dict(color=color, lw=1.6, ls=ls, marker=marker)


def new_figure(w, h, grid="both"):
    """A figure on an Agg canvas; its axes get a light grid on the x, y or both axes."""
    matplotlib.rcParams["axes.grid.axis"] = grid
    fig = Figure(figsize=(w, h), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save(fig, out_dir, name):
    # Few ticks on automatic axes (every tick is several artists: most of the drawing time);
    # PNG only, fast zlib: the figures are for the page; the same folder gives the same bytes.
    for ax in fig.axes:
        for axis, nbins in ((ax.yaxis, 4), (ax.xaxis, 6)):
            if isinstance(axis.get_major_locator(), AutoLocator):
                axis.set_major_locator(MaxNLocator(nbins))
                ticks_in_view(axis)
    draw_once(fig)
    write_png(os.path.join(out_dir, name + ".png"), np.asarray(fig.canvas.buffer_rgba()))


# What matplotlib computes more than once while drawing one figure, computed once per draw (the
# same results: nothing they depend on changes during a draw; the PNGs are the same bytes):
# - every Axis updates its ticks (locator, formatter, each tick's position and label) and measures
#   its tick labels twice per draw, the second time to place its axis label;
# - a legend lays out its boxes again at every level of its nesting (each packer asks its
#   children for their extents, then each child computes its own again to draw itself), and
#   every text box measures "lp" each time, unlike the texts (whose metrics matplotlib caches).
# The names are matplotlib's (3.6); a matplotlib without one of them draws as it does.
_MEMO_METHODS = [(cls, name) for cls, name in
                 ((getattr(_offsetbox, "VPacker", None), "get_extent_offsets"),
                  (getattr(_offsetbox, "HPacker", None), "get_extent_offsets"),
                  (getattr(_offsetbox, "TextArea", None), "get_extent"),
                  (getattr(_offsetbox, "DrawingArea", None), "get_extent"))
                 if cls is not None and name in vars(cls)]


def _memoized(method, memo):
    def once(self, renderer):
        key = (method, id(self), id(renderer))
        if key not in memo:
            memo[key] = (self, method(self, renderer))  # self kept: its id is not reused
        return memo[key][1]
    return once


def _axis_once(axis, name, memo):
    method = getattr(axis, name)

    def once(*args, **kwargs):
        if kwargs:  # not how matplotlib 3.6 calls them: no memo
            return method(*args, **kwargs)
        key = (name, id(axis)) + tuple(id(a) for a in args)
        if key not in memo:
            memo[key] = (args, method(*args))  # args kept: their ids are not reused
        return memo[key][1]
    return once


def draw_once(fig):
    """fig.canvas.draw(), with the repeated work above done once."""
    memo = {}
    axes_names = ("_update_ticks", "_get_ticklabel_bboxes")
    patched = []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for name in axes_names:
                if callable(getattr(type(axis), name, None)) and name not in vars(axis):
                    setattr(axis, name, _axis_once(axis, name, memo))
                    patched.append((axis, name))
    saved = [(cls, name, vars(cls)[name]) for cls, name in _MEMO_METHODS]
    try:
        for cls, name, method in saved:
            setattr(cls, name, _memoized(method, memo))
        fig.canvas.draw()
    finally:
        for cls, name, method in saved:
            setattr(cls, name, method)
        for axis, name in patched:
            delattr(axis, name)


def ticks_in_view(axis):
    """The axis' ticks fixed to those of its locator that lie in its (final) view: a locator
    gives one more tick beyond each end, which matplotlib makes (a tick is five artists, ~0.8 ms)
    and does not draw. Kept only where the formatter labels the ticks in view as it does with all
    of them (the same labels and offset text); otherwise the axis is left as it is."""
    locs = list(axis.get_majorticklocs())  # the view is settled (autoscaled) first
    lo, hi = sorted(axis.get_view_interval())
    slack = 1e-6 * (hi - lo)  # wider than matplotlib's own tolerance: no drawn tick is lost
    keep = [k for k, v in enumerate(locs) if lo - slack <= v <= hi + slack]
    if len(keep) == len(locs) or not keep:
        return
    formatter = axis.get_major_formatter()
    labels, offset = formatter.format_ticks(locs), formatter.get_offset()
    kept = [locs[k] for k in keep]
    same = (formatter.format_ticks(kept) == [labels[k] for k in keep]
            and formatter.get_offset() == offset)
    if same:
        axis.set_major_locator(FixedLocator(kept))
    else:
        formatter.set_locs(locs)


def png_chunk(tag, data):
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))


def write_png(path, rgba):
    """An opaque RGBA image (h x w x 4, the Agg canvas on the white figure) as an 8-bit RGB PNG:
    no filter, zlib level 1 (about a third of the time savefig's PIL encoder takes; the pixels are
    those savefig writes, the alpha channel, 255 everywhere, is left out)."""
    h, w = rgba.shape[:2]
    raw = np.empty((h, 1 + 3 * w), dtype=np.uint8)
    raw[:, 0] = 0  # filter type of each row: none
    pixels = raw[:, 1:].reshape(h, w, 3)  # a view of raw (each row's pixels are contiguous)
    assert pixels.base is raw
    pixels[...] = rgba[:, :, :3]  # copied once, without an intermediate RGB array
    data = (b"\x89PNG\r\n\x1a\n"
            + png_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + png_chunk(b"IDAT", zlib.compress(raw, 1)) + png_chunk(b"IEND", b""))
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def series(m, key):
    return np.array([num(h[key]) for h in m["horizons"]])


def is_single_imu(method):
    return method.startswith("imu") and method[3:].isdigit()


def tested_indices(m, test_horizons=()):
    """Indices of m's tested horizons (the baseline's: those of test_horizons)."""
    if m["is_baseline"]:
        return [k for k, h in enumerate(m["horizons"])
                if any(abs(h["horizon_s"] - t) < 1e-9 for t in test_horizons)]
    return [k for k, h in enumerate(m["horizons"]) if h["tested"]]


def verdict_markers(ax, m, x, y, st):
    """Markers at every tested horizon of a method: filled = significantly better, bottom half
    filled = significantly worse, hollow = no significant difference (or no verdict)."""
    for fill, verdicts in (("full", ("better",)), ("bottom", ("worse",)), ("none", None)):
        ks = [k for k in tested_indices(m) if (m["horizons"][k]["verdict"] in verdicts if verdicts else
                                               m["horizons"][k]["verdict"] not in ("better", "worse"))]
        ks = [k for k in ks if math.isfinite(y[k])]
        if not ks:
            continue
        ax.plot(x[ks], y[ks], ls="none", marker=st["marker"], ms=6.5, mec=st["color"], mew=1.3,
                mfc=st["color"] if fill != "none" else "white", fillstyle=fill if fill != "none" else "full",
                mfcalt="white")


def fig_improvement(summary, data, out_dir):
    # Fused methods with their CI bands on the left; single IMUs in a panel of their own.
    fig = new_figure(12, 5)
    ax, ax_imu = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.11, top=0.9, wspace=0.18)
    for a in (ax, ax_imu):
        a.axhline(0.0, color="black", lw=1.2, label="AVE (baseline)")
    for m in summary["methods"][1:]:
        x = series(m, "horizon_s")
        y = series(m, "improvement_pct")
        st = method_style(m["method"])
        target = ax_imu if is_single_imu(m["method"]) else ax
        target.plot(x, y, label=label(m["method"]), color=st["color"], lw=st["lw"], ls=st["ls"],
                    marker=st["marker"], ms=6.5, mfc="white", markevery=tested_indices(m) or None)
        if target is ax:
            lo = np.array([num(h["improvement_ci"]["lo"]) for h in m["horizons"]])
            hi = np.array([num(h["improvement_ci"]["hi"]) for h in m["horizons"]])
            ax.fill_between(x, lo, hi, color=st["color"], alpha=0.12, lw=0)
        verdict_markers(target, m, x, y, st)
    ax_imu.set_xlabel("open-loop horizon [s]")
    ax_imu.set_title("Single IMUs against AVE", fontsize=10)
    ax.set_xlabel("open-loop horizon [s]")
    ax.set_ylabel("improvement over AVE [%]")
    ax.set_title("Improvement over AVE, 95% bootstrap CI; tested horizons: filled better,\n"
                 "half-filled worse, hollow no significant difference (Holm)", fontsize=9)
    for a in (ax, ax_imu):
        a.legend(fontsize=8, ncol=2, loc="lower left")
    save(fig, out_dir, "fig_improvement")


def t_quantile_975(dof):
    """The 97.5 % quantile of Student's t with dof degrees of freedom (Cornish-Fisher expansion
    about the normal quantile; exact values for 1 and 2; within 1e-3 from 3 on)."""
    if dof <= 0:
        return float("nan")
    if dof == 1:
        return 12.706204736
    if dof == 2:
        return 4.302652730
    z = 1.959963985
    g1 = (z ** 3 + z) / 4.0
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96.0
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384.0
    g4 = (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160.0
    return z + g1 / dof + g2 / dof ** 2 + g3 / dof ** 3 + g4 / dof ** 4


def mean_ci(values):
    """Mean over tracks (rows) per horizon (columns) and its 95 % t interval."""
    n = values.shape[0]
    mean = values.mean(axis=0)
    if n < 2:
        nan = np.full_like(mean, np.nan)
        return mean, nan, nan
    half = t_quantile_975(n - 1) * values.std(axis=0, ddof=1) / math.sqrt(n)
    return mean, mean - half, mean + half


def fig_errors(summary, data, out_dir):
    fig = new_figure(12, 5)
    ax, ax_imu = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.11, top=0.9, wspace=0.18)
    base = summary["methods"][0]["method"]
    for m in summary["methods"]:
        name = m["method"]
        x = series(m, "horizon_s")
        mean, lo, hi = (1e3 * v for v in data["ci"][name])
        st = method_style(name)
        for target in ((ax, ax_imu) if name == base else
                       ((ax_imu,) if is_single_imu(name) else (ax,))):
            target.plot(x, mean, label=label(name), color=st["color"], lw=st["lw"], ls=st["ls"],
                        marker=st["marker"], ms=5, mfc="white",
                        markevery=tested_indices(m, summary["test_horizons_s"]) or None)
            target.fill_between(x, lo, hi, color=st["color"], alpha=0.15, lw=0)
    ax.set_ylabel("orientation error |Log(R_true^T R_est)| [mrad]")
    ax.set_title("Mean error over tracks with its 95% interval (t, per horizon); fused methods",
                 fontsize=10)
    ax_imu.set_title("single IMUs", fontsize=10)
    for a in (ax, ax_imu):
        a.set_xlabel("open-loop horizon [s]")
        a.legend(fontsize=8, ncol=2, loc="upper left")
    save(fig, out_dir, "fig_errors")


def fused_methods(summary):
    return [m for m in summary["methods"][1:] if not is_single_imu(m["method"])]


def fig_paired(summary, data, out_dir):
    """Per-track differences method - baseline at each tested horizon, every fused method side by
    side within each horizon's group: every track a dot, the median a bar, the quartiles a line."""
    methods = fused_methods(summary) or summary["methods"][1:]
    test_h = summary["test_horizons_s"]
    base = summary["methods"][0]["method"]
    rng = np.random.RandomState(7)  # the jitter: fixed, the same folder gives the same figure
    hs_all = series(summary["methods"][0], "horizon_s")
    cols = [int(np.argmin(np.abs(hs_all - h))) for h in test_h]
    cols = [c for c, h in zip(cols, test_h) if abs(hs_all[c] - h) < 1e-9]
    fig = new_figure(12, 4.6, grid="y")
    ax = fig.subplots()
    fig.subplots_adjust(left=0.07, right=0.99, bottom=0.11, top=0.84)
    k = len(methods)
    width = 0.8 / max(1, k)
    pos = np.arange(len(cols))
    for j, m in enumerate(methods):
        d = 1e3 * (data["values"][m["method"]][:, cols] - data["values"][base][:, cols])
        st = method_style(m["method"])
        x = pos - 0.4 + width * (j + 0.5)
        if d.size:
            jitter = rng.uniform(-0.3 * width, 0.3 * width, size=d.shape)
            ax.scatter((x[None, :] + jitter).ravel(), d.ravel(), s=6, color=st["color"], alpha=0.45, lw=0,
                       marker=st["marker"], label="%s - %s" % (label(m["method"]), label(base)))
            q1, med, q3 = np.percentile(d, [25, 50, 75], axis=0)
            ax.vlines(x, q1, q3, color=st["color"], lw=2.4)
            ax.hlines(med, x - 0.45 * width, x + 0.45 * width, color="black", lw=1.8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xticks(pos)
    ax.set_xticklabels([fmt_h(hs_all[c]) for c in cols])
    ax.set_xlim(-0.5, len(cols) - 0.5)
    ax.set_xlabel("open-loop horizon [s]")
    ax.set_ylabel("per-track error difference [mrad]")
    ax.legend(fontsize=8, ncol=min(k, 6), loc="lower left", bbox_to_anchor=(0.0, 1.0), markerscale=2.5)
    ax.set_title("Paired per-track differences against %s (< 0: the method is better; dots: tracks, "
                 "black bar: median, coloured line: quartiles)" % label(base), fontsize=10, pad=24)
    save(fig, out_dir, "fig_paired")


def fig_axis_usage(summary, data, out_dir):
    usage = summary["axis_usage"]
    imus = usage["imus"]
    agree = summary["agreement"].get("per_axis", [None] * 3)
    n_bac = max(1, usage.get("tracks_bac", 0))
    n_oracle = max(1, usage.get("tracks_oracle", 0))
    fig = new_figure(10, 3.8, grid="y")
    ax = fig.subplots()
    fig.subplots_adjust(left=0.07, right=0.99, bottom=0.2, top=0.9)
    n = len(imus)
    ticks, names = [], []
    for a in range(3):
        x = np.arange(n) + a * (n + 1)
        bac = [100.0 * usage["bac"][i][a] / n_bac for i in range(n)]
        oracle = [100.0 * usage["oracle"][i][a] / n_oracle for i in range(n)]
        ax.bar(x - 0.2, bac, width=0.4, color="#1f77b4", label="BAC" if a == 0 else None)
        ax.bar(x + 0.2, oracle, width=0.4, color="#aaaaaa", hatch="//", label="oracle" if a == 0 else None)
        ticks += list(x)
        names += [label(i) for i in imus]
        title = "axis %s" % AXES[a]
        if agree[a] is not None:
            title += " (agreement %.0f%%)" % (100.0 * agree[a])
        ax.text(a * (n + 1) + (n - 1) / 2.0, -0.16, title, transform=ax.get_xaxis_transform(),
                ha="center", va="top", fontsize=10)
    ax.set_xticks(ticks)
    ax.set_xticklabels(names, fontsize=8)
    ax.set_ylabel("tracks choosing this IMU's axis [%]")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("Axis choice per axis: BAC and the oracle", fontsize=10)
    save(fig, out_dir, "fig_axis_usage")


def fig_axis_choice(summary, data, out_dir):
    """Which IMU each axis was taken from, track by track in run order (for a recording: in
    time), by BAC and by the oracle: one row per axis and IMU."""
    choice = data["axis_choice"]
    tracks = [t for t in data["included"] if t in choice]
    imus = summary["axis_usage"]["imus"]
    n = len(imus)
    fig = new_figure(11, 4.6, grid="x")
    ax = fig.subplots()
    fig.subplots_adjust(left=0.1, right=0.99, bottom=0.11, top=0.86)
    t = np.array(tracks)
    for a in range(3):
        row0 = (2 - a) * (n + 1)  # x on top
        bac = np.array([choice[k][0][a] for k in tracks])
        oracle = np.array([choice[k][1][a] for k in tracks])
        fallback = np.array([choice[k][2] for k in tracks], dtype=bool)
        ax.scatter(t, row0 + oracle, s=60, marker="s", facecolors="none", edgecolors="#888888", lw=1.2,
                   label="oracle" if a == 0 else None)
        colors = [imu_color("imu%d" % i) if i >= 0 else "#000000" for i in bac]
        ax.scatter(t, row0 + bac, s=20, marker="o", c=colors, label="BAC" if a == 0 else None)
        if fallback.any():
            ax.scatter(t[fallback], row0 + bac[fallback], s=60, marker="x", color="black",
                       label="BAC fallback" if a == 0 else None)
        if a < 2:
            ax.axhline(row0 - 1, color="0.6", lw=0.8)
    ax.set_yticks([(2 - a) * (n + 1) + i for a in range(3) for i in range(n)])
    ax.set_yticklabels(["%s: %s" % (AXES[a], label(imus[i])) for a in range(3) for i in range(n)],
                       fontsize=8)
    ax.set_ylim(-0.8, 3 * (n + 1) - 1.2)
    ax.set_xlabel("track (run order)")
    ax.legend(fontsize=8, ncol=3, loc="lower right", bbox_to_anchor=(1.0, 1.0))
    ax.set_title("Axis choice over the run: the IMU each axis was taken from, per track\n"
                 "(dots: BAC, coloured by IMU; squares: oracle)", fontsize=10, loc="left")
    save(fig, out_dir, "fig_axis_choice")


def fig_typical_track(summary, data, out_dir):
    typical = data["typical"]
    aided, open_loop = typical["aided"], typical["open_loop"]
    imus = sorted({s.split("_")[1] for s in aided if s.startswith("e_imu")},
                  key=lambda s: int(s[3:]) if s[3:].isdigit() else 0)
    fig = new_figure(11, 6.5)
    fig.subplots_adjust(left=0.07, right=0.99, bottom=0.08, top=0.94, wspace=0.2, hspace=0.12)
    grid = fig.add_gridspec(3, 2, width_ratios=[1.3, 1.0])
    for a, axis in enumerate(AXES):
        ax = fig.add_subplot(grid[a, 0])
        chosen = aided.get("bac_chosen_" + axis)
        chosen_imu = int(round(chosen[1][-1])) if chosen else -1
        for imu in imus:
            key = "e_%s_%s" % (imu, axis)
            if key not in aided:
                continue
            t, v = aided[key]
            is_chosen = imu == "imu%d" % chosen_imu
            ax.plot(t, 1e3 * np.array(v), color=imu_color(imu),
                    lw=2.2 if is_chosen else 0.9, ls="-" if is_chosen else ":",
                    label=label(imu) + (" (chosen)" if is_chosen else ""))
        ax.set_ylabel("axis %s [mrad]" % axis)
        ax.legend(fontsize=7, loc="upper right", ncol=len(imus))
        if a == 0:
            ax.set_title("aided (stage B) per-axis error, bold = BAC's choice", fontsize=10)
        if a == 2:
            ax.set_xlabel("time [s]")
    ax = fig.add_subplot(grid[:, 1])
    names = [s[: -len("_angle")] for s in open_loop if s.endswith("_angle")]
    order = {"bac": 0, "bac2": 1, "oracle": 2, "ave": 3}
    names.sort(key=lambda n: (order.get(n, 4), n))
    for name in names:
        t, v = open_loop[name + "_angle"]
        st = method_style(name)
        ax.plot(t, 1e3 * np.array(v), label=label(name), color=st["color"], lw=st["lw"], ls=st["ls"])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("orientation error [mrad]")
    ax.set_title("open loop (stage C)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    save(fig, out_dir, "fig_typical_track")


# ---------------------------------------------------------------------------------------------
# Verdict sentences: one per method, from the same per-horizon verdicts the tables show

def join_horizons(hs):
    return ", ".join(fmt_h(h) for h in hs) + " s"


def horizon_span(hs, tested):
    """The horizons hs (a subset of the tested horizons, in order) in words: a run of three or
    more consecutive tested horizons as "a s to b s", otherwise listed."""
    idx = [tested.index(h) for h in hs]
    if len(hs) >= 3 and idx == list(range(idx[0], idx[0] + len(idx))):
        return "%s s to %s s" % (fmt_h(hs[0]), fmt_h(hs[-1]))
    return join_horizons(hs)


def verdict_sentence(m, base_label, withheld=()):
    """One sentence on method m against the baseline that says what its tested horizons say: at
    how many horizons it is better or worse, which, and up to which horizon it is better from the
    first on. A withheld verdict says so and why."""
    name = label(m["method"])
    tested = [h for h in m["horizons"] if h["tested"]]
    hs = [h["horizon_s"] for h in tested]
    n = len(tested)
    if withheld:
        return "%s: no verdict, withheld (%s)." % (name, "; ".join(withheld))
    if n == 0:
        return "%s: no horizon was tested." % name
    by = {}
    for h in tested:
        by.setdefault(h["verdict"], []).append(h["horizon_s"])
    better, worse = by.pop("better", []), by.pop("worse", [])
    none = by.pop("no significant difference", [])
    few = by.pop("too few tracks for a verdict", [])
    other = sorted(h for v in by.values() for h in v)  # "no verdict" or unknown: not a verdict
    if len(few) == n:
        return ("%s: too few tracks for a verdict at any of the %d tested horizons (%s)."
                % (name, n, horizon_span(few, hs)))
    if len(other) == n:
        return "%s: no verdict at any of the %d tested horizons." % (name, n)
    if len(better) == n:
        return ("%s is significantly better than %s at every tested horizon (%d of %d, %s)."
                % (name, base_label, n, n, horizon_span(better, hs)))
    if len(worse) == n:
        return ("%s is significantly worse than %s at every tested horizon (%d of %d, %s)."
                % (name, base_label, n, n, horizon_span(worse, hs)))
    if len(none) == n:
        return ("%s is not significantly different from %s at any of the %d tested horizons "
                "(%s)." % (name, base_label, n, horizon_span(none, hs)))
    parts = []
    if better:
        parts.append("significantly better than %s at %d of %d tested horizons (%s)"
                     % (base_label, len(better), n, horizon_span(better, hs)))
    if worse:
        parts.append(("significantly worse at %d (%s)" if better else
                      "significantly worse than %s at %%d of %d tested horizons (%%s)" % (base_label, n))
                     % (len(worse), horizon_span(worse, hs)))
    rest = []
    if none:
        rest.append("not significantly different at the other %d (%s)" % (len(none), horizon_span(none, hs)))
    if few:
        rest.append("too few tracks for a verdict at %d (%s)" % (len(few), horizon_span(few, hs)))
    if other:
        rest.append("no verdict at %d (%s)" % (len(other), join_horizons(other)))
    text = "%s is %s" % (name, ", ".join(parts))
    if rest:
        text += ", and " + ", ".join(rest)
    up_to = m.get("better_up_to_s")
    if better and up_to is not None and len(better) > 1:
        text += "; better at every tested horizon from %s s up to %s s" % (fmt_h(hs[0]), fmt_h(up_to))
    return text + "."


# ---------------------------------------------------------------------------------------------
# The scenario table: IMU errors and mountings per IMU, camera, protocol

def fmt_value(v):
    """A scenario value, compact: numbers to 4 significant digits, lists and maps inline."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return "%.4g" % v
    if isinstance(v, list):
        return "[" + ", ".join(fmt_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return ", ".join("%s: %s" % (k, fmt_value(x)) for k, x in v.items())
    return str(v)


def scenario_blocks(doc, why):
    if doc is None:
        return [("p", "No scenario table: %s." % why)]
    out = [("p", "From scenario.resolved.yaml (every default filled in): %s, IMU rate %s Hz."
            % (doc.get("name", "?"), fmt_value(doc.get("imu_rate_hz", "?"))))]
    imus = doc.get("imus") or []
    if imus:
        keys = []
        for imu in imus:
            for k in imu:
                if k != "name" and k not in keys:
                    keys.append(k)
        rows = [["IMU error / mounting"] + [str(imu.get("name", i)) for i, imu in enumerate(imus)]]
        for k in keys:
            rows.append([k] + [fmt_value(imu[k]) if k in imu else "" for imu in imus])
        out.append(("table", rows))
    for section in ("camera", "protocol"):
        if isinstance(doc.get(section), dict):
            out.append(("p", section.capitalize() + ":"))
            out.append(("table", [[section, "value"]] +
                        [[k, fmt_value(v)] for k, v in doc[section].items()]))
    return out


# ---------------------------------------------------------------------------------------------
# Report

def horizon_entry(m, h_s):
    for h in m["horizons"]:
        if abs(h["horizon_s"] - h_s) < 1e-9:
            return h
    return None


def stage_b_fit_blocks(md):
    """Stage B's chi2/dof over the tracks (summary metadata stage_b_chi2_dof), and the warning
    bacsim gave when its median lies outside [0.5, 2] (stage_b_fit_warning)."""
    if md.get("stage_b_fit_warning"):
        return [("strong", "Warning: %s." % md["stage_b_fit_warning"])]
    if md.get("stage_b_chi2_dof"):
        return [("p", "Stage B's chi2/dof: %s (reference weighting %s; a warning outside [0.5, 2])."
                 % (md["stage_b_chi2_dof"], md.get("reference_weighting", "?")))]
    return []


def build_content(summary, data):
    """Everything the report says, as (kind, payload) blocks rendered to Markdown and HTML."""
    md = summary["metadata"]
    opts = summary["options"]
    base = opts.get("baseline", "ave")
    blocks = []
    blocks.append(("h1", "bacsim report: %s" % md.get("scenario", "(unnamed scenario)")))
    if md.get("scenario_description"):
        blocks.append(("p", md["scenario_description"]))

    tested = [m for m in summary["methods"] if not m["is_baseline"]]
    n_inc = summary["tracks"]["included"]
    withheld = summary.get("verdict_withheld") or []
    if withheld:
        # A failed or suspect stage, or most tracks excluded: the numbers below are shown, the
        # verdict is not given.
        blocks.append(("strong", "no verdict: %s." % "; ".join(withheld)))
    blocks.append(("p", "Verdicts against %s (%d tracks, Wilcoxon signed-rank on the per-track "
                        "differences, Holm-adjusted over the tested horizons, alpha %g):"
                   % (label(base), n_inc, opts.get("alpha", 0.05))))
    blocks.append(("list", [verdict_sentence(m, label(base), withheld) for m in tested]))
    best = summary.get("versus_best_baseline")
    if best and best.get("methods"):
        # The BAC family against the strongest of the literature's baselines (summary.json
        # "versus_best_baseline": the same tests with that method as the baseline).
        blocks.append(("p", "Verdicts against the best baseline from the literature, %s (the lowest "
                            "mean error over the tested horizons on these tracks; same tests):"
                       % label(best["baseline"])))
        blocks.append(("list", [verdict_sentence(m, label(best["baseline"]), withheld)
                                for m in best["methods"]]))
    blocks.extend(stage_b_fit_blocks(md))

    rows = [["key", "value"]]
    first = ["scenario", "seed", "version", "git_describe", "threads", "resolved_scenario"]
    for k in first + sorted(k for k in md if k not in first and k != "scenario_description"):
        if k in md:
            rows.append([k, md[k]])
    rows.append(["tracks", "%d included of %d" % (n_inc, summary["tracks"]["total"])])
    rows.append(["bootstrap", "%s resamples, %s interval, seed %s"
                 % (opts.get("bootstrap"), opts.get("ci_method"), opts.get("seed"))])
    blocks.append(("h2", "Run"))
    blocks.append(("table", rows))

    blocks.append(("h2", "Improvement over %s" % label(base)))
    blocks.append(("p", "Improvement = 100 (1 - mean error of the method / mean error of %s) "
                        "over the included tracks at each open-loop horizon; the 95%% interval "
                        "is a paired bootstrap over tracks. p is the two-sided Wilcoxon "
                        "signed-rank p on the per-track differences, Holm-adjusted over the "
                        "tested horizons %s s of each method; the verdict is at alpha %g."
                        % (label(base), ", ".join(fmt_h(h) for h in summary["test_horizons_s"]),
                           opts.get("alpha", 0.05))))
    rows = [["method", "horizon [s]", "mean error [mrad]", "95% CI of the mean [mrad]",
             "improvement [%]", "95% CI [%]", "p (raw)", "p (Holm)", "verdict"]]
    ave = summary["methods"][0]

    def mean_ci_cell(m, h_s):
        k = next(i for i, h in enumerate(m["horizons"]) if abs(h["horizon_s"] - h_s) < 1e-9)
        _, lo, hi = data["ci"][m["method"]]
        return "[%s, %s]" % (fmt_mrad(lo[k]), fmt_mrad(hi[k]))

    for m in tested:
        for h_s in summary["report_horizons_s"]:
            h = horizon_entry(m, h_s)
            if h is None:
                continue
            rows.append([label(m["method"]), fmt_h(h_s), fmt_mrad(h["mean_rad"]), mean_ci_cell(m, h_s),
                         fmt_pct(h["improvement_pct"]),
                         fmt_ci(h["improvement_ci"]["lo"], h["improvement_ci"]["hi"]),
                         fmt_p(h["wilcoxon"]["p_two_sided"]), fmt_p(h["p_holm"]),
                         h["verdict"] or "not tested"])
    for h_s in summary["report_horizons_s"]:
        h = horizon_entry(ave, h_s)
        if h is not None:
            rows.append([label(base) + " (baseline)", fmt_h(h_s), fmt_mrad(h["mean_rad"]),
                         mean_ci_cell(ave, h_s), "0", "", "", "", ""])
    blocks.append(("table", rows))
    if summary["missing_horizons_s"]:
        blocks.append(("p", "Not on the horizon grid of this run (open loop too short?): %s s."
                       % ", ".join(fmt_s(h) for h in summary["missing_horizons_s"])))

    rows = [["method", "significantly better up to", "better at [s]", "worse at [s]",
             "no significant difference at [s]", "too few tracks for a verdict at [s]"]]
    for m in tested:
        up = m["better_up_to_s"]
        by = {}
        for h in m["horizons"]:
            if h["tested"]:
                by.setdefault(h["verdict"], []).append(fmt_h(h["horizon_s"]))
        rows.append([label(m["method"]), "%s s" % fmt_s(up) if up is not None else "-",
                     ", ".join(by.get("better", [])) or "-", ", ".join(by.get("worse", [])) or "-",
                     ", ".join(by.get("no significant difference", [])) or "-",
                     ", ".join(by.get("too few tracks for a verdict", [])) or "-"])
    blocks.append(("table", rows))

    blocks.append(("h2", "Axis choice"))
    agr = summary["agreement"]
    usage = summary["axis_usage"]
    per_axis = agr.get("per_axis", [None] * 3)
    text = ("BAC-oracle agreement: BAC chose the same IMU as the oracle (the axis that truly had the smallest error "
            "over the window) on %s of %d tracks for x, %s for y, %s for z, and on all three "
            "axes on %s; chance is %s per axis. BAC fell back to a better-conditioned "
            "composition on %d tracks."
            % (pct(per_axis[0]), agr.get("tracks_compared", 0), pct(per_axis[1]),
               pct(per_axis[2]), pct(agr.get("all_axes")), pct(agr.get("chance_per_axis")),
               usage.get("bac_fallbacks", 0)))
    conds = [v[3] for v in data["axis_choice"].values() if math.isfinite(v[3])]
    if conds:
        text += " Condition number of the composition: median %.3g, max %.3g." % (
            float(np.median(conds)), max(conds))
    blocks.append(("p", text))
    rows = [["IMU"] + ["BAC %s" % a for a in AXES] + ["oracle %s" % a for a in AXES]]
    for i, imu in enumerate(usage["imus"]):
        rows.append([label(imu)] + [str(c) for c in usage["bac"][i]] +
                    [str(c) for c in usage["oracle"][i]])
    blocks.append(("table", rows))

    blocks.append(("h2", "Scenario"))
    blocks.extend(scenario_blocks(data["scenario"], data["scenario_why"]))

    blocks.append(("h2", "Excluded tracks"))
    excl = summary["tracks"].get("excluded_list", [])
    if not excl:
        blocks.append(("p", "None."))
    else:
        reasons = summary["tracks"].get("exclusion_reasons", {})
        blocks.append(("p", "%d of %d tracks excluded: %s." % (
            len(excl), summary["tracks"]["total"],
            "; ".join("%s (%d)" % (r, c) for r, c in sorted(reasons.items())))))
        blocks.append(("table", [["track", "reason"]] + [[str(e["track"]), e["reason"]]
                                                          for e in excl]))

    blocks.append(("h2", "Figures"))
    captions = [
        ("fig_improvement", "Improvement over %s against open-loop horizon with 95%% bootstrap "
                            "bands (paper Fig. 3); markers at every tested horizon of every "
                            "method: filled significantly better, half-filled significantly worse, "
                            "hollow no significant difference (Holm)." % label(base)),
        ("fig_errors", "Mean orientation error against horizon per method, shaded: the 95% "
                       "interval of the mean over tracks (t interval per horizon); markers at the "
                       "tested horizons."),
        ("fig_paired", "Per-track paired differences of each fused method's error minus %s's at "
                       "each tested horizon (what the Wilcoxon test ranks): dots are tracks, bars "
                       "medians, lines quartiles." % label(base)),
        ("fig_axis_usage", "How often each axis of each IMU was chosen by BAC and by the oracle "
                           "(paper Fig. 2)."),
        ("fig_axis_choice", "The axis choice over the run: for every track in run order, the IMU "
                            "each axis was taken from by BAC (dots, coloured by IMU) and by the "
                            "oracle (squares)."),
    ]
    if data["typical"] is not None:
        captions.append(("fig_typical_track", "A typical track%s: per-axis errors in the aided "
                                              "part, BAC's chosen axes bold, and each method's "
                                              "open-loop error (paper Fig. 4)."
                         % (" (track %s)" % md["typical_track"] if "typical_track" in md else "")))
    for name, caption in captions:
        blocks.append(("figure", (name + ".png", caption)))
    return blocks


def pct(v):
    return "n/a" if v is None or not math.isfinite(v) else "%.0f%%" % (100.0 * v)


def render_md(blocks):
    out = []
    for kind, payload in blocks:
        if kind == "h1":
            out.append("# " + payload)
        elif kind == "h2":
            out.append("## " + payload)
        elif kind == "p":
            out.append(payload)
        elif kind == "strong":
            out.append("**" + payload + "**")
        elif kind == "list":
            out.extend("- " + item for item in payload)
        elif kind == "table":
            cells = [[c.replace("|", "\\|") for c in row] for row in payload]
            out.append("| " + " | ".join(cells[0]) + " |")
            out.append("|" + "---|" * len(cells[0]))
            out.extend("| " + " | ".join(row) + " |" for row in cells[1:])
        elif kind == "figure":
            out.append("![%s](%s)\n\n*%s*" % (payload[1], payload[0], payload[1]))
        out.append("")
    return "\n".join(out)


def render_html(blocks, title):
    e = html.escape
    out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
           "<title>%s</title>" % e(title),
           "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;"
           "color:#222}table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #bbb;"
           "padding:3px 8px;text-align:left;font-size:90%}th{background:#eee}"
           "img{max-width:100%}figure{margin:1.5em 0}figcaption{font-style:italic}</style>",
           "</head><body>"]
    for kind, payload in blocks:
        if kind in ("h1", "h2"):
            out.append("<%s>%s</%s>" % (kind, e(payload), kind))
        elif kind == "p":
            out.append("<p>%s</p>" % e(payload))
        elif kind == "strong":
            out.append("<p><strong>%s</strong></p>" % e(payload))
        elif kind == "list":
            out.append("<ul class=\"verdicts\">" + "".join("<li><strong>%s</strong></li>" % e(item)
                                                          for item in payload) + "</ul>")
        elif kind == "table":
            out.append("<table>")
            out.append("<tr>" + "".join("<th>%s</th>" % e(c) for c in payload[0]) + "</tr>")
            for row in payload[1:]:
                out.append("<tr>" + "".join("<td>%s</td>" % e(c) for c in row) + "</tr>")
            out.append("</table>")
        elif kind == "figure":
            out.append("<figure><img src=\"%s\" alt=\"%s\"><figcaption>%s</figcaption></figure>"
                       % (e(payload[0]), e(payload[1]), e(payload[1])))
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def write_atomically(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def _marker_copied_by_name(set_marker):
    """MarkerStyle._set_marker, where a named marker (every marker here) is copied by making it
    again from its name, fill style and cap and join styles (a few attribute sets) instead of a
    deep copy of its attributes (paths, transforms, a bound method: ~0.1 ms, and matplotlib copies
    the markers of three lines for every tick it makes). The same marker either way: a named
    marker's paths and transforms follow from those four; any other marker is deep-copied."""
    names = getattr(MarkerStyle, "markers", {})

    def _set_marker(self, marker):
        if isinstance(marker, MarkerStyle) and getattr(marker, "_user_transform", 0) is None:
            name = getattr(marker, "_marker", None)
            if isinstance(name, (str, int)) and not isinstance(name, bool) and name in names:
                self._fillstyle = marker._fillstyle
                self._user_transform = None
                self._user_capstyle = marker._user_capstyle
                self._user_joinstyle = marker._user_joinstyle
                return set_marker(self, name)
        return set_marker(self, marker)
    return _set_marker


def draw_figures(summary, data, out_dir):
    """Every figure, once, in this process (forking workers cost more than they saved)."""
    figures = [fig_improvement, fig_errors, fig_paired, fig_axis_usage, fig_axis_choice]
    if data["typical"] is not None:
        figures.append(fig_typical_track)
    set_marker = vars(MarkerStyle).get("_set_marker")
    if set_marker is not None:
        MarkerStyle._set_marker = _marker_copied_by_name(set_marker)
    try:
        for fn in figures:
            fn(summary, data, out_dir)
    finally:
        if set_marker is not None:
            MarkerStyle._set_marker = set_marker


def sequential_and_power_blocks(summary, out_dir):
    """What a sequential look (summary.json "sequential", `run --until-verdict`) and a power
    estimate (power.json, `bacsim power`) add to the verdicts: a sentence each."""
    blocks = []
    seq = summary.get("sequential")
    if seq:
        blocks.append(("p", "Sequential verdict: look %d of at most %d, %d tracks used of at most %d; this "
                            "look's tests at alpha %.3g, alpha spent %.3g of %.3g (%s-type alpha spending, "
                            "Lan & DeMets 1983, Bonferroni over the looks)."
                       % (seq["look"], seq["max_looks"], summary["tracks"]["total"], seq["max_tracks"],
                          seq["alpha_look"], seq["alpha_spent"], seq["alpha_total"], seq["spending"])))
    path = os.path.join(out_dir, "power.json")
    if os.path.exists(path):
        with open(path) as f:
            pw = json.load(f)
        lines = []
        for h in pw["horizons"]:
            n = ("about %d tracks" % h["tracks"]) if h["tracks"] else ("more than %d tracks" % pw["max_tracks"])
            lines.append("to detect +%g %% at %s s: %s (power %.2f +- %.2f)"
                         % (pw["effect_pct"], fmt_h(h["horizon_s"]), n, h["power_at_tracks"], h["power_se"]))
        blocks.append(("p", "Tracks needed for power %g (bacsim power: %s vs %s, the pilot's %d tracks' paired "
                            "differences resampled, %d resamples per size):"
                       % (pw["power"], label(pw["method"]), label(pw["baseline"]), pw["pilot_tracks"],
                          pw["resamples"])))
        blocks.append(("list", lines))
    return blocks


def make_report(out_dir):
    if not os.path.isdir(out_dir):
        raise ReportError("%s: not a folder" % out_dir)
    paths = {k: os.path.join(out_dir, k + ext) for k, ext in
             (("summary", ".json"), ("tracks", ".csv"), ("axis_choice", ".csv"),
              ("typical_track", ".csv"), ("scenario", ".resolved.yaml"))}
    summary = load_summary(paths["summary"])
    tracks = load_tracks(paths["tracks"])
    axis_choice = load_axis_choice(paths["axis_choice"])
    typical = load_typical(paths["typical_track"])
    included, values = check_consistency(summary, tracks, axis_choice, paths)
    scenario, scenario_why = load_scenario(paths["scenario"])
    data = {"values": values, "included": included, "axis_choice": axis_choice,
            "typical": typical, "scenario": scenario, "scenario_why": scenario_why,
            "ci": {name: mean_ci(v) for name, v in values.items()}}

    draw_figures(summary, data, out_dir)
    blocks = build_content(summary, data)
    at = next((i + 1 for i, b in enumerate(blocks) if b[0] == "list"), len(blocks))
    blocks[at:at] = sequential_and_power_blocks(summary, out_dir)
    title = blocks[0][1]
    write_atomically(os.path.join(out_dir, "report.md"), render_md(blocks))
    write_atomically(os.path.join(out_dir, "report.html"), render_html(blocks, title))


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        sys.stderr.write(__doc__)
        return 0 if len(argv) == 2 else 2
    try:
        make_report(argv[1])
    except ReportError as exc:
        sys.stderr.write("make_report: error: %s\n" % exc)
        return 2
    print("report written to %s" % os.path.join(argv[1], "report.html"))
    return 0


if __name__ == "__main__":
    code = main(sys.argv)
    # Out at once: the interpreter's teardown (freeing matplotlib's ~100,000 objects one by one)
    # costs CPU and does nothing for the files, which are all written and closed by now.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
