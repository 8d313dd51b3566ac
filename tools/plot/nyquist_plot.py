#!/usr/bin/env python3
"""Nyquist plots of the stability certificate (`axis-stability --plot`), two panels.

usage: nyquist_plot.py --csv FILE --out FILE.png [--eq7 X] [--k2 X] [--k-limit X] [--min-k2 X] [--title T]
Reads the curve points (columns kind,x,re,im; kind "continuous": x = w in rad/s, G(jw); kind "sampled": x = f in
Hz, L(e^jθ) for θ in (0, pi]). Left: G(jw) of the paper's continuous loop and the circle criterion's disk of the
sector [1, inf) (centre -1/2, radius 1/2), the paper's Fig. 8. Right: the sampled loop's L(e^jθ), the same disk
dashed, the disk of the certified sector [1, k2] (diameter [-1, -1/k2]) and the point -1/k_limit where the loop
becomes unstable. Negative frequencies (the mirror image) are drawn thin.
"""
import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def load(path):
    curves = {"continuous": ([], [], []), "sampled": ([], [], [])}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            x, re, im = curves[row["kind"]]
            x.append(float(row["x"]))
            re.append(float(row["re"]))
            im.append(float(row["im"]))
    return curves


def number(s):
    return None if s in (None, "null") else float(s)


def disk(ax, k1, k2, **kw):
    """The circle criterion's disk of the sector [k1, k2]: diameter [-1/k1, -1/k2] on the real axis."""
    a, b = -1.0 / k1, (0.0 if k2 is None or math.isinf(k2) else -1.0 / k2)
    ax.add_patch(Circle(((a + b) / 2.0, 0.0), abs(b - a) / 2.0, **kw))


def curve(ax, re, im, colour, label):
    ax.plot(re, im, color=colour, lw=1.6, label=label)
    ax.plot(re, [-y for y in im], color=colour, lw=0.7, ls=":")


def zoom(ax, draw, half):
    """An inset around the origin, where the curve meets the disks as w -> inf (or f -> the Nyquist frequency)."""
    z = ax.inset_axes([0.58, 0.03, 0.4, 0.4])
    draw(z)
    z.axhline(0.0, color="grey", lw=0.5)
    z.axvline(0.0, color="grey", lw=0.5)
    z.set_xlim(-1.6 * half, 0.4 * half)
    z.set_ylim(-half, half)
    z.set_aspect("equal")
    z.tick_params(labelsize=6)
    ax.indicate_inset_zoom(z, edgecolor="grey")


def frame(ax, title):
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.axvline(0.0, color="grey", lw=0.5)
    ax.set_xlim(-2.2, 0.8)
    ax.set_ylim(-1.8, 1.8)
    ax.set_aspect("equal")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=8)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--csv", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--eq7")
    p.add_argument("--k2")
    p.add_argument("--k-limit")
    p.add_argument("--min-k2")
    p.add_argument("--title", default="")
    a = p.parse_args()
    curves = load(a.csv)
    eq7, k2, klim, min_k2 = number(a.eq7), number(a.k2), number(a.k_limit), number(a.min_k2)

    fig, (left, right) = plt.subplots(1, 2, figsize=(11.5, 5.6), layout="constrained")
    _, re, im = curves["continuous"]

    def draw_left(ax):
        disk(ax, 1.0, None, facecolor="tab:red", alpha=0.18, edgecolor="tab:red", label="disk of sector [1, inf)")
        curve(ax, re, im, "tab:blue", "G(jw), w > 0")

    draw_left(left)
    zoom(left, draw_left, 0.1)
    eq7_text = "" if eq7 is None else f": Eq. (7) = {eq7:.4g}, inf(1 + Re 1/G) = {1.0 - eq7:.4g}"
    frame(left, "continuous loop (Fig. 8)" + eq7_text)

    f, re2, im2 = curves["sampled"]

    def draw_right(ax):
        disk(ax, 1.0, None, fill=False, edgecolor="tab:red", ls="--", lw=1.0, label="disk of [1, inf)")
        if k2 is not None and k2 > 1.0:
            disk(ax, 1.0, k2, facecolor="tab:orange", alpha=0.3, edgecolor="tab:orange",
                 label=f"disk of certified [1, {k2:.4g}]")
        if min_k2 is not None and min_k2 > 1.0:
            disk(ax, 1.0, min_k2, fill=False, edgecolor="black", lw=0.8, ls="-.",
                 label=f"disk of required [1, {min_k2:.4g}]")
        curve(ax, re2, im2, "tab:blue", f"L(e^jθ), 0 < f <= {f[-1]:.4g} Hz")
        if klim is not None:
            ax.plot([-1.0 / klim], [0.0], "kx", ms=8, label=f"-1/k_limit, k_limit = {klim:.4g}")

    draw_right(right)
    if klim is not None:
        zoom(right, draw_right, max(1.5 / klim, 0.02))
    frame(right, "sampled loop" + ("" if k2 is None else f": sector [1, {k2:.4g}] certified"))
    fig.suptitle(a.title, fontsize=10)
    fig.savefig(a.out, dpi=130)


if __name__ == "__main__":
    main()
