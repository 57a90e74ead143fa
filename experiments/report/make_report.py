#!/usr/bin/env python3
"""Figures and a readable report from a bacsim result folder.

    make_report.py OUT_DIR

Reads OUT_DIR/summary.json, tracks.csv, axis_choice.csv, exclusions.csv (optional) and
typical_track.csv (optional); writes fig_improvement, fig_errors, fig_axis_usage and
fig_typical_track (PNG and SVG), report.md and report.html into OUT_DIR. Needs only the Python
standard library, numpy and matplotlib (Debian: python3-numpy, python3-matplotlib).
Exits with status 2 and a message naming the file (and line) on missing or malformed input.
"""

import csv
import html
import json
import math
import os
import sys


class ReportError(Exception):
    """Bad input: the message names the file and, where it can, the line."""


try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    # Fixed ids inside the SVGs (they are random otherwise): the same folder gives the same files.
    matplotlib.rcParams["svg.hashsalt"] = "bacsim"
    import matplotlib.pyplot as plt
except ImportError as exc:  # pragma: no cover - depends on the machine
    sys.stderr.write(
        "make_report: error: %s; needs numpy and matplotlib (Debian: apt-get install "
        "python3-numpy python3-matplotlib; a pyenv/venv python3 may lack them, try "
        "/usr/bin/python3)\n" % exc
    )
    sys.exit(2)

AXES = ("x", "y", "z")
FIGURES = ("fig_improvement", "fig_errors", "fig_axis_usage", "fig_typical_track")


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


def load_tracks(path):
    """{track: {method: (horizons array, angles array)}}."""
    data = {}
    for line, (track, method, h, a) in read_csv(path, ["track", "method", "horizon_s",
                                                       "angle_rad"]):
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


def check_consistency(summary, tracks, axis_choice, paths):
    """Refuse files from different runs: the summary's means and axis counts must follow from
    tracks.csv and axis_choice.csv."""
    excluded = {e["track"] for e in summary["tracks"].get("excluded_list", [])}
    included = sorted(t for t in tracks if t not in excluded)
    n_inc = summary["tracks"].get("included")
    if len(included) != n_inc:
        raise ReportError("%s holds %d included tracks but summary.json says %d: files from "
                          "different runs?" % (paths["tracks"], len(included), n_inc))
    for m in summary["methods"]:
        name = m["method"]
        for h in m["horizons"]:
            vals = []
            for t in included:
                if name not in tracks[t]:
                    raise ReportError("%s: track %d has no method '%s'"
                                      % (paths["tracks"], t, name))
                hs, a = tracks[t][name]
                k = int(np.argmin(np.abs(hs - h["horizon_s"])))
                if abs(hs[k] - h["horizon_s"]) > 1e-9:
                    raise ReportError("%s: track %d, method '%s' has no horizon %g s"
                                      % (paths["tracks"], t, name, h["horizon_s"]))
                vals.append(a[k])
            mean = float(np.mean(vals))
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


# ---------------------------------------------------------------------------------------------
# Figures

IMU_COLORS = ["#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]


def imu_color(method):
    """The colour of IMU k (method "imuk") in every figure."""
    if not (method.startswith("imu") and method[3:].isdigit()):
        return "#7f7f7f"
    return IMU_COLORS[int(method[3:]) % len(IMU_COLORS)]


def method_style(method):
    styles = {
        "bac": dict(color="#1f77b4", lw=2.2, ls="-"),
        "bac2": dict(color="#ff7f0e", lw=1.8, ls="-"),
        "oracle": dict(color="#555555", lw=1.5, ls="--"),
        "ave": dict(color="black", lw=1.5, ls="-"),
        "mse_weighted": dict(color="#2ca02c", lw=2.0, ls="-"),
        "pruned_ave": dict(color="#9467bd", lw=2.0, ls="-."),
    }
    if method in styles:
        return styles[method]
    return dict(color=imu_color(method), lw=1.2, ls=":")


def save(fig, out_dir, name):
    fig.savefig(os.path.join(out_dir, name + ".png"), dpi=130)
    # No date in the SVG's metadata: the same folder gives the same files.
    fig.savefig(os.path.join(out_dir, name + ".svg"), metadata={"Date": None})
    plt.close(fig)


def series(m, key):
    return np.array([num(h[key]) for h in m["horizons"]])


def is_single_imu(method):
    return method.startswith("imu") and method[3:].isdigit()


def fig_improvement(summary, out_dir):
    # Fused methods with their CI bands on the left; single IMUs (curves only) in a panel of
    # their own, so that the bands stay readable.
    fig, (ax, ax_imu) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [3, 2]})
    ax_imu.axhline(0.0, color="black", lw=1.2, label="AVE (baseline)")
    for m in summary["methods"][1:]:
        if is_single_imu(m["method"]):
            ax_imu.plot(series(m, "horizon_s"), series(m, "improvement_pct"), label=label(m["method"]),
                        **method_style(m["method"]))
    ax_imu.set_xlabel("open-loop horizon [s]")
    ax_imu.set_title("Single IMUs against AVE", fontsize=10)
    ax_imu.grid(alpha=0.3)
    ax_imu.legend(fontsize=8, loc="best")
    ax.axhline(0.0, color="black", lw=1.2, label="AVE (baseline)")
    for m in summary["methods"][1:]:
        if is_single_imu(m["method"]):
            continue
        x = series(m, "horizon_s")
        y = series(m, "improvement_pct")
        lo = np.array([num(h["improvement_ci"]["lo"]) for h in m["horizons"]])
        hi = np.array([num(h["improvement_ci"]["hi"]) for h in m["horizons"]])
        st = method_style(m["method"])
        ax.plot(x, y, label=label(m["method"]), **st)
        ax.fill_between(x, lo, hi, color=st["color"], alpha=0.15, lw=0)
        if m["method"] in ("bac", "bac2"):
            for h in m["horizons"]:
                if h["tested"] and h["improvement_pct"] is not None:
                    marker = {"better": "o", "worse": "x"}.get(h["verdict"], "o")
                    face = st["color"] if h["verdict"] == "better" else "white"
                    ax.plot(h["horizon_s"], h["improvement_pct"], marker=marker, ms=6,
                            mfc=face, mec=st["color"], ls="none")
    bac = next((m for m in summary["methods"] if m["method"] == "bac"), None)
    if bac is not None and bac["better_up_to_s"] is not None:
        ax.axvline(bac["better_up_to_s"], color="#1f77b4", lw=0.8, ls=":")
    ax.set_xlabel("open-loop horizon [s]")
    ax.set_ylabel("improvement over AVE [%]")
    ax.set_title("Improvement over AVE with 95% bootstrap CI (filled marker: significantly "
                 "better, Holm)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2, loc="best")
    fig.tight_layout()
    save(fig, out_dir, "fig_improvement")


def fig_errors(summary, out_dir):
    fig, ax = plt.subplots(figsize=(8, 5))
    for m in summary["methods"]:
        x = series(m, "horizon_s")
        mean = 1e3 * series(m, "mean_rad")
        st = method_style(m["method"])
        ax.plot(x, mean, label=label(m["method"]), **st)
        if m["method"] in ("bac", summary["options"].get("baseline", "ave")):
            p95 = 1e3 * series(m, "p95_rad")
            ax.fill_between(x, mean, p95, color=st["color"], alpha=0.12, lw=0)
    ax.set_xlabel("open-loop horizon [s]")
    ax.set_ylabel("orientation error |Log(R_true^T R_est)| [mrad]")
    ax.set_title("Mean error over tracks; shading up to the 95th percentile for BAC and the "
                 "baseline", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    save(fig, out_dir, "fig_errors")


def fig_axis_usage(summary, out_dir):
    usage = summary["axis_usage"]
    imus = usage["imus"]
    agree = summary["agreement"].get("per_axis", [None] * 3)
    n_bac = max(1, usage.get("tracks_bac", 0))
    n_oracle = max(1, usage.get("tracks_oracle", 0))
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.8), sharey=True)
    x = np.arange(len(imus))
    for a, ax in enumerate(axes):
        bac = [100.0 * usage["bac"][i][a] / n_bac for i in range(len(imus))]
        oracle = [100.0 * usage["oracle"][i][a] / n_oracle for i in range(len(imus))]
        ax.bar(x - 0.2, bac, width=0.4, color="#1f77b4", label="BAC")
        ax.bar(x + 0.2, oracle, width=0.4, color="#aaaaaa", label="oracle")
        ax.set_xticks(x)
        ax.set_xticklabels([label(i) for i in imus])
        title = "axis %s" % AXES[a]
        if agree[a] is not None:
            title += " (agreement %.0f%%)" % (100.0 * agree[a])
        ax.set_title(title, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("tracks choosing this IMU's axis [%]")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    save(fig, out_dir, "fig_axis_usage")


def fig_typical_track(typical, out_dir):
    aided, open_loop = typical["aided"], typical["open_loop"]
    imus = sorted({s.split("_")[1] for s in aided if s.startswith("e_imu")},
                  key=lambda s: int(s[3:]) if s[3:].isdigit() else 0)
    fig = plt.figure(figsize=(11, 6.5))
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
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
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
        ax.plot(t, 1e3 * np.array(v), label=label(name), **method_style(name))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("orientation error [mrad]")
    ax.set_title("open loop (stage C)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, out_dir, "fig_typical_track")


# ---------------------------------------------------------------------------------------------
# Report

def horizon_entry(m, h_s):
    for h in m["horizons"]:
        if abs(h["horizon_s"] - h_s) < 1e-9:
            return h
    return None


def build_content(summary, axis_choice, have_typical):
    """Everything the report says, as (kind, payload) blocks rendered to Markdown and HTML."""
    md = summary["metadata"]
    opts = summary["options"]
    base = opts.get("baseline", "ave")
    blocks = []
    blocks.append(("h1", "bacsim report: %s" % md.get("scenario", "(unnamed scenario)")))
    if md.get("scenario_description"):
        blocks.append(("p", md["scenario_description"]))

    tested = [m for m in summary["methods"] if not m["is_baseline"]]
    bac = next((m for m in tested if m["method"] == "bac"), None)
    n_inc = summary["tracks"]["included"]
    withheld = summary.get("verdict_withheld") or []
    if withheld:
        # A failed or suspect stage, or most tracks excluded: the numbers below are shown, the
        # verdict is not given.
        blocks.append(("strong", "no verdict: %s." % "; ".join(withheld)))
    elif bac is not None:
        if bac["better_up_to_s"] is not None:
            head = "BAC significantly better than %s up to %s s" % (label(base),
                                                                  fmt_s(bac["better_up_to_s"]))
        else:
            head = "BAC not significantly better than %s at the first tested horizon" % label(base)
        blocks.append(("strong", head + " (%d tracks, Holm-adjusted Wilcoxon signed-rank, "
                                        "alpha %g)." % (n_inc, opts.get("alpha", 0.05))))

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
    rows = [["method", "horizon [s]", "mean error [mrad]", "improvement [%]", "95% CI [%]",
             "p (raw)", "p (Holm)", "verdict"]]
    ave = summary["methods"][0]
    for m in tested:
        for h_s in summary["report_horizons_s"]:
            h = horizon_entry(m, h_s)
            if h is None:
                continue
            rows.append([label(m["method"]), fmt_h(h_s), fmt_mrad(h["mean_rad"]),
                         fmt_pct(h["improvement_pct"]),
                         fmt_ci(h["improvement_ci"]["lo"], h["improvement_ci"]["hi"]),
                         fmt_p(h["wilcoxon"]["p_two_sided"]), fmt_p(h["p_holm"]),
                         h["verdict"] or "not tested"])
    for h_s in summary["report_horizons_s"]:
        h = horizon_entry(ave, h_s)
        if h is not None:
            rows.append([label(base) + " (baseline)", fmt_h(h_s), fmt_mrad(h["mean_rad"]),
                         "0", "", "", "", ""])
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
    conds = [v[3] for v in axis_choice.values() if math.isfinite(v[3])]
    if conds:
        text += " Condition number of the composition: median %.3g, max %.3g." % (
            float(np.median(conds)), max(conds))
    blocks.append(("p", text))
    rows = [["IMU"] + ["BAC %s" % a for a in AXES] + ["oracle %s" % a for a in AXES]]
    for i, imu in enumerate(usage["imus"]):
        rows.append([label(imu)] + [str(c) for c in usage["bac"][i]] +
                    [str(c) for c in usage["oracle"][i]])
    blocks.append(("table", rows))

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
                            "bands (paper Fig. 3); filled markers: significantly better after "
                            "Holm." % label(base)),
        ("fig_errors", "Mean orientation error against horizon per method, shaded up to the "
                       "95th percentile over tracks."),
        ("fig_axis_usage", "How often each axis of each IMU was chosen by BAC and by the oracle "
                           "(paper Fig. 2)."),
    ]
    if have_typical:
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


def draw_figures(summary, typical, out_dir):
    """The figures, on two processes where there are two cores: drawing them is most of the
    report's time (4.3 s of 5 on one core for the default experiment), and they are independent.
    The same files either way; a figure that fails raises here."""
    jobs = [(fig_improvement, summary), (fig_axis_usage, summary), (fig_errors, summary)]
    if typical is not None:
        jobs.insert(0, (fig_typical_track, typical))
    processes = min(2, os.cpu_count() or 1, len(jobs))
    if processes < 2 or not hasattr(os, "fork"):
        for fn, data in jobs:
            fn(data, out_dir)
        return
    import multiprocessing

    # Forked children inherit the jobs (data and functions) and the loaded matplotlib; a
    # child's exception is re-raised by starmap.
    _JOBS[:] = jobs
    try:
        with multiprocessing.get_context("fork").Pool(processes) as pool:
            pool.starmap(_draw_one, [(i, out_dir) for i in range(len(jobs))], chunksize=1)
    finally:
        _JOBS.clear()


_JOBS = []  # draw_figures' jobs, read by the forked children


def _draw_one(i, out_dir):
    fn, data = _JOBS[i]
    fn(data, out_dir)


def make_report(out_dir):
    if not os.path.isdir(out_dir):
        raise ReportError("%s: not a folder" % out_dir)
    paths = {k: os.path.join(out_dir, k + ext) for k, ext in
             (("summary", ".json"), ("tracks", ".csv"), ("axis_choice", ".csv"),
              ("typical_track", ".csv"))}
    summary = load_summary(paths["summary"])
    tracks = load_tracks(paths["tracks"])
    axis_choice = load_axis_choice(paths["axis_choice"])
    typical = load_typical(paths["typical_track"])
    check_consistency(summary, tracks, axis_choice, paths)

    draw_figures(summary, typical, out_dir)
    blocks = build_content(summary, axis_choice, typical is not None)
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
    sys.exit(main(sys.argv))
