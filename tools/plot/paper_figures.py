#!/usr/bin/env python3
"""The paper's Fig. 9 (y(t) of every case) and Fig. 10 (u_c(t)) from axis-sim's per-case CSV files.

usage: paper_figures.py --csv-dir DIR --out-dir DIR [--title T] [--count M] [--step M] CASE [CASE ...]
Reads DIR/CASE.csv (columns t,y,v,u,u_f,u_c) and writes OUT/fig9_y.png and OUT/fig10_uc.png.
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {
    "exact": dict(color="black", lw=1.6),
    "over": dict(color="tab:red", lw=1.1),
    "over_kubo": dict(color="tab:orange", lw=1.1, ls="--"),
    "under": dict(color="tab:blue", lw=1.1),
    "under_kubo": dict(color="tab:cyan", lw=1.1, ls="--"),
    "proposed": dict(color="tab:green", lw=1.6),
}


def load(path):
    cols = {k: [] for k in ("t", "y", "v", "u", "u_f", "u_c")}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            for k in cols:
                cols[k].append(float(row[k]))
    return cols


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--csv-dir", required=True)
    p.add_argument("--out-dir", required=True)
    p.add_argument("--title", default="")
    p.add_argument("--count", type=float, default=1e-6, help="encoder count, m")
    p.add_argument("--step", type=float, default=1e-3, help="reference step, m")
    p.add_argument("--zoom", type=float, default=0.3, help="time span of the left panels, s")
    p.add_argument("cases", nargs="+")
    a = p.parse_args()
    os.makedirs(a.out_dir, exist_ok=True)
    data = {c: load(os.path.join(a.csv_dir, c + ".csv")) for c in a.cases}

    # Fig. 9: y(t). Left: the transient in mm. Right: the whole run, error in counts near the target.
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 5))
    for c, d in data.items():
        st = STYLE.get(c, {})
        ax1.plot(d["t"], [y * 1e3 for y in d["y"]], label=c, **st)
        ax2.plot(d["t"], [(y - a.step) / a.count for y in d["y"]], label=c, **st)
    ax1.set_xlim(0, a.zoom)
    ax1.axhline(a.step * 1e3, color="grey", lw=0.6, ls=":")
    ax1.set_xlabel("t [s]")
    ax1.set_ylabel("y [mm]")
    ax1.set_title("Fig. 9: y(t), transient")
    ax2.set_ylim(-10, 10)
    ax2.axhspan(-1, 1, color="grey", alpha=0.2, label="±1 count")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("y - y_r [counts]")
    ax2.set_title("y(t) - y_r near the target, whole run")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(a.title)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out_dir, "fig9_y.png"), dpi=110)
    plt.close(fig)

    # Fig. 10: u_c(t).
    fig, axes = plt.subplots(len(data), 1, figsize=(11, 1.9 * len(data)), sharex=True)
    if len(data) == 1:
        axes = [axes]
    for ax, (c, d) in zip(axes, data.items()):
        ax.plot(d["t"], d["u_c"], label=c + ": u_c", **STYLE.get(c, {}))
        ax.plot(d["t"], d["u"], color="grey", lw=0.7, label="u (PD)")
        ax.set_ylabel("[N]")
        ax.set_xlim(0, a.zoom)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[0].set_title("Fig. 10: compensated controller output u_c(t)  " + a.title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out_dir, "fig10_uc.png"), dpi=110)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
