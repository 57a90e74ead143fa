#!/usr/bin/env python3
"""Figure of a clock-offset search: the correlation written by `bacsim sync --curve` over the
searched offsets, with the peak marked. Usage: plot_sync.py CURVE.csv OUT.png [PUBLISHED_S]"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) not in (3, 4):
        sys.stderr.write(__doc__ + "\n")
        return 2
    lag, corr = [], []
    with open(argv[1], newline="") as f:
        for row in csv.DictReader(f):
            lag.append(float(row["offset_s"]))
            corr.append(float(row["correlation"]))
    if not lag:
        sys.stderr.write("%s: no rows\n" % argv[1])
        return 1
    k = max(range(len(corr)), key=corr.__getitem__)
    center = lag[len(lag) // 2]
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(9, 3.2))
    x = [v - center for v in lag]
    for a in (ax, zoom):
        a.plot(x, corr, lw=1.2, marker="." if a is zoom else None)
        a.axvline(x[k], color="C3", lw=0.8, ls="--", label="grid peak")
        if len(argv) == 4:
            a.axvline(float(argv[3]) - center, color="k", lw=0.8, ls=":", label="published")
        a.set_xlabel("offset - %.6f s [s]" % center)
        a.grid(alpha=0.3)
    ax.set_ylabel("correlation of |w|")
    ax.set_title("search range")
    zoom.set_xlim(x[k] - 0.05, x[k] + 0.05)
    zoom.set_ylim(min(corr[max(0, k - 8):k + 9]) - 0.01, 1.005)
    zoom.set_title("around the peak")
    zoom.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=80)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
