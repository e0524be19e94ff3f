#!/usr/bin/env python3
"""Plots the Fig. 6 reproduction (Nakano, CVPR 2023, Figs. 6a/6b) from the CSV of bench_fig6.

Usage: plot_fig6.py FIG6_CSV [--out docs/fig6_nspt.png] [--x ratio|n]

Two panels (phi = 30 and 80 deg), mean NSPT on a logarithmic y axis (semi-log, as in the paper)
against log n with the inlier ratio n / (n + 2) in the tick labels, or (--x ratio) against the
inlier ratio on a linear axis as in the paper. Needs matplotlib (Debian: python3-matplotlib,
i.e. run it with /usr/bin/python3 if another python3 comes first on PATH).
"""

import argparse
import csv
import os
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")  # Headless: write a file, never open a window.
import matplotlib.pyplot as plt  # noqa: E402

# Plot order and styles; the GroundTruth rows of the CSV (convexity reference) are skipped.
METHODS = [
    ("DLT", dict(color="tab:blue", marker="o")),
    ("DLT+LM", dict(color="tab:gray", marker="x", linestyle="--")),
    ("ConvexDLT+bbox", dict(color="tab:red", marker="s")),
    ("ConvexDLT+minrect", dict(color="tab:green", marker="^")),
    ("ConvexDLT+minquad", dict(color="tab:purple", marker="v")),
]


def read_rows(path):
    """Returns {phi: {method: [(n, inlier_ratio, nspt_mean, trials), ...]}} sorted by n."""
    data = defaultdict(lambda: defaultdict(list))
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            data[float(row["phi_deg"])][row["method"]].append(
                (int(row["n"]), float(row["inlier_ratio"]), float(row["nspt_mean"]),
                 int(row["trials"])))
    for per_method in data.values():
        for points in per_method.values():
            points.sort()
    return data


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", help="CSV written by bench_fig6 --csv")
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--out", default=os.path.join(here, "..", "docs", "fig6_nspt.png"))
    parser.add_argument("--x", choices=["ratio", "n"], default="n",
                        help="x axis: log n labelled with the inlier ratio (default), or the "
                             "inlier ratio n/(n+2) in %% on a linear axis (as in the paper)")
    args = parser.parse_args()

    data = read_rows(args.csv)
    phis = sorted(data)
    fig, axes = plt.subplots(1, len(phis), figsize=(6.0 * len(phis), 4.6), sharey=True)
    if len(phis) == 1:
        axes = [axes]
    for ax, phi in zip(axes, phis):
        trials = 0
        for method, style in METHODS:
            points = data[phi].get(method)
            if not points:
                continue
            xs = [p[1] * 100.0 if args.x == "ratio" else p[0] for p in points]
            ys = [p[2] for p in points]
            trials = max(trials, max(p[3] for p in points))
            ax.semilogy(xs, ys, label=method, linewidth=1.5, markersize=4, **style)
        if args.x == "n":
            # Log n spreads the high-ratio end that a linear ratio axis crams into 98-99.8%;
            # the tick labels give both n and the inlier ratio.
            ax.set_xscale("log")
            ns = [p[0] for p in next(iter(data[phi].values()))]
            ticks = [n for n in ns if n in (8, 14, 30, 70, 200, 500, 998)] or ns
            ax.set_xticks(ticks)
            ax.set_xticklabels([f"{n}\n{100.0 * n / (n + 2):.1f}%" for n in ticks])
            ax.minorticks_off()
            ax.set_xlabel("true inliers n (+ 2 outliers) / inlier ratio n / (n + 2)")
        else:
            ax.set_xlabel("inlier ratio n / (n + 2) [%]")
        ax.set_title(f"phi = {phi:.0f} deg ({trials} trials per point)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("mean NSPT")
    axes[-1].legend(loc="upper right", fontsize=8)
    fig.suptitle("Fig. 6 reproduction: mean NSPT on the Fig. 5 scene (sigma = 2 px)")
    fig.tight_layout()
    out = os.path.normpath(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
