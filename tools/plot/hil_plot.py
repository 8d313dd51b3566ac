"""Plots of a tools/hil run: the XY path (xy_path.png) and each axis's position y(t) and command u_c(t)
(axes.png), from the run's hil_log.csv. usage: hil_plot.py DIR"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0 if len(sys.argv) == 2 else 2
    out = sys.argv[1]
    rows = list(csv.DictReader(open(os.path.join(out, "hil_log.csv"))))
    by = {1: [], 2: []}
    for r in rows:
        by.setdefault(int(r["node"]), []).append(r)
    x = {int(r["tick"]): int(r["position"]) for r in by[1]}
    y = {int(r["tick"]): int(r["position"]) for r in by[2]}
    ticks = sorted(set(x) & set(y))

    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot([x[t] * 1e-3 for t in ticks], [y[t] * 1e-3 for t in ticks], lw=0.8)
    ax.set_xlabel("X (mm)")
    ax.set_ylabel("Y (mm)")
    ax.set_title("XY stage over CAN (two CiA 402 drives, lock-step)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "xy_path.png"), dpi=120)

    fig, axs = plt.subplots(2, 2, figsize=(12, 6), sharex=True)
    for col, (node, name) in enumerate(((1, "X"), (2, "Y"))):
        t = [int(r["tick"]) * 1e-3 for r in by[node]]
        axs[0][col].plot(t, [int(r["position"]) * 1e-3 for r in by[node]], lw=0.8)
        axs[0][col].set_ylabel(f"{name} position y (mm)")
        axs[1][col].plot(t, [float(r["u_c"]) for r in by[node]], lw=0.6, color="tab:red")
        axs[1][col].set_ylabel(f"{name} command u_c (N)")
        axs[1][col].set_xlabel("time (s, axis ticks / 1 kHz)")
        for a in (axs[0][col], axs[1][col]):
            a.grid(True, lw=0.3)
    fig.suptitle("Each axis: y(t) and u_c(t)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "axes.png"), dpi=120)
    print(f"hil_plot: {os.path.join(out, 'xy_path.png')}, {os.path.join(out, 'axes.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
