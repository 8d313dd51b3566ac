#!/usr/bin/env python3
"""Pass/fail of `axis-sim sweep` over the real plant's fs-fc plane, one panel per compensator.

usage: sweep_plot.py --csv FILE --out FILE.png [--title T] [--fs-nominal N --fc-nominal N]
Reads the sweep's per-case CSV. Each cell is one (fs+, fc+) pair of the real plant; its colour and label are the
fraction of the cell's cases (steps, -x asymmetries, Stribeck velocities) that pass. A '*' marks cells with cases
where Eq. (5) or (6) does not hold for the real plant; a black frame marks the nominal plant.
"""
import argparse
import csv
import math
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def key(x):
    return round(float(x), 6)  # the grid's levels, free of float noise


def load(path):
    cells = defaultdict(lambda: [0, 0, False])  # (comp, fs, fc) -> [cases, passed, any violating]
    order = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            comp = row["compensator"]
            if comp not in order:
                order.append(comp)
            c = cells[(comp, key(row["fs_pos"]), key(row["fc_pos"]))]
            c[0] += 1
            c[1] += int(row["pass"])
            c[2] = c[2] or row["eq5_eq6_hold"] == "0"
    return order, cells


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--csv", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--title", default="")
    p.add_argument("--fs-nominal", type=float, help="frame the cell of this fs, N")
    p.add_argument("--fc-nominal", type=float, help="frame the cell of this fc, N")
    a = p.parse_args()
    order, cells = load(a.csv)
    if not order:
        sys.exit("sweep_plot.py: no cases in " + a.csv)
    fs_levels = sorted({k[1] for k in cells})
    fc_levels = sorted({k[2] for k in cells})

    n = len(order)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols + 1.0, 4.0 * rows + 0.7), squeeze=False,
                             layout="constrained")
    cmap = matplotlib.colormaps["RdYlGn"].copy()
    cmap.set_bad("lightgrey")
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax, comp in zip(axes.flat, order):
        grid = [[float("nan")] * len(fs_levels) for _ in fc_levels]
        total = passed = 0
        for i, fc in enumerate(fc_levels):
            for j, fs in enumerate(fs_levels):
                c = cells.get((comp, fs, fc))
                if not c:
                    ax.text(j, i, "fs<=fc", ha="center", va="center", fontsize=7, color="dimgrey")
                    continue
                total += c[0]
                passed += c[1]
                frac = c[1] / c[0]
                grid[i][j] = frac
                label = f"{frac:.2f}" + ("*" if c[2] else "")
                ax.text(j, i, label, ha="center", va="center", fontsize=9,
                        color="white" if frac < 0.15 or frac > 0.85 else "black")
        im = ax.imshow(grid, origin="lower", cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
        ax.set_xticks(range(len(fs_levels)), [f"{x:g}" for x in fs_levels])
        ax.set_yticks(range(len(fc_levels)), [f"{x:g}" for x in fc_levels])
        ax.set_xlabel("real fs (+x) [N]")
        ax.set_ylabel("real fc (+x) [N]")
        if a.fs_nominal is not None and a.fc_nominal is not None:
            nf, nc = key(a.fs_nominal), key(a.fc_nominal)
            if nf in fs_levels and nc in fc_levels:
                ax.add_patch(plt.Rectangle((fs_levels.index(nf) - 0.5, fc_levels.index(nc) - 0.5), 1, 1,
                                           fill=False, edgecolor="black", lw=2))
        ax.set_title(f"{comp}\n{100.0 * passed / total:.1f} % pass ({total} cases)", fontsize=11)
    fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.7, label="fraction of the cell's cases passing")
    sup = a.title + ("\n" if a.title else "")
    sup += "pass: |final error| <= 1 count and no limit cycle; * = cell has cases violating Eq. (5)/(6); "
    sup += "frame = nominal plant"
    fig.suptitle(sup, fontsize=10)
    fig.savefig(a.out, dpi=110, format="png")


if __name__ == "__main__":
    main()
