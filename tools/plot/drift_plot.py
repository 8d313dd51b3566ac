#!/usr/bin/env python3
"""The law's estimates following a drifting plant, from `axis-sim drift-run --csv`.

usage: drift_plot.py --csv FILE --out FILE.png [--title T] [--count M]
Top: per direction, the plant's true f_s(t) and f_c(t) (lines) and, at the end of each move, the learned
break-away, the on-line Coulomb estimate and the f_u in force (markers): Eq. (5) wants f_o above f_s, Eq. (6) f_u
below f_c. Bottom: each move's final error in counts, with the one-count band.
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--count", type=float, default=1e-6, help="metres per encoder count")
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print("drift_plot.py: no rows", file=sys.stderr)
        return 1
    col = {k: [float(r[k]) for r in rows] for k in rows[0]}
    t = col["t_s"]
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True, gridspec_kw={"height_ratios": [3, 3, 2]})
    for ax, side, name in ((axes[0], "pos", "+x"), (axes[1], "neg", "-x")):
        ax.plot(t, col[f"fs_{side}_true"], color="tab:red", lw=1.5, label="plant f_s(t)")
        ax.plot(t, col[f"fc_{side}_true"], color="tab:blue", lw=1.5, label="plant f_c(t)")
        learned = [(x, y) for x, y in zip(t, col[f"learned_{side}"]) if y > 0]
        est = [(x, y) for x, y in zip(t, col[f"coulomb_{side}"]) if y > 0]
        if learned:
            ax.plot(*zip(*learned), ".", color="tab:red", ms=3, alpha=0.6, label="learned break-away")
        if est:
            ax.plot(*zip(*est), ".", color="tab:blue", ms=3, alpha=0.6, label="on-line Coulomb estimate")
        ax.step(t, col[f"fu_{side}"], where="post", color="k", lw=1.0, label="f_u in force")
        ax.set_ylabel(f"{name}: force [N]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=3)
    e = [x / a.count for x in col["final_error_m"]]
    axes[2].plot(t, e, ".", ms=3, color="tab:green")
    axes[2].axhspan(-1, 1, color="tab:green", alpha=0.1, label="one count")
    axes[2].set_ylabel("final error [counts]")
    axes[2].set_xlabel("time [s]")
    axes[2].grid(alpha=0.3)
    axes[2].legend(loc="upper right", fontsize=8)
    fig.suptitle(("following a drifting plant: " + a.title) if a.title else "following a drifting plant")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
