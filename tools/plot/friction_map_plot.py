#!/usr/bin/env python3
"""The friction table's calibration against the plant's true friction, from `axis-sim friction-map --csv`.

usage: friction_map_plot.py --csv FILE --out FILE.png [--title T]
Top: per direction, the true f_s(x) and f_c(x) at the nodes (lines) and the table's values (markers). Bottom: each
node's error in % per quantity, with the +-5 % band the calibration is held to.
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
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print("friction_map_plot.py: no rows", file=sys.stderr)
        return 1
    x = [1e3 * float(r["x_m"]) for r in rows]
    col = lambda k: [float(r[k]) for r in rows]  # noqa: E731
    fig, (top, bot) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    styles = [("fs_pos", "tab:red", "f_s +x"), ("fs_neg", "tab:orange", "f_s -x"), ("fc_pos", "tab:blue", "f_c +x"),
              ("fc_neg", "tab:cyan", "f_c -x")]
    for key, c, label in styles:
        top.plot(x, col(key + "_true"), color=c, lw=1.2, label=label + " (true)")
        top.plot(x, col(key), "o", color=c, ms=3.5, mfc="none", label=label + " (table)")
        bot.plot(x, col(key + "_pct"), "o-", color=c, ms=3, lw=0.8, label=label)
    top.set_ylabel("force [N]")
    top.legend(ncol=4, fontsize=7, loc="upper left")
    top.grid(alpha=0.3)
    if a.title:
        top.set_title(a.title)
    bot.axhspan(-5, 5, color="0.9", zorder=0)
    bot.axhline(0, color="0.5", lw=0.6)
    bot.set_ylabel("error [%]")
    bot.set_xlabel("position [mm]")
    bot.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
