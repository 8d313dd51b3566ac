#!/usr/bin/env python3
"""Markdown table of an `axis-sim sweep --json` run with variants (--drift, --ripple, --plants, --disturbances).

usage: sweep_table.py [--compensator NAME] [FILE.json ...]   (stdin without files)

One row per variant and drive delay of the compensator (default proposed-sampled), over all of its cases: the drift
per direction, the ripple, the delay, the cases violating Eqs. (5)/(6) with the configured f_o/f_u, the pass
fraction (two decimals, so that one case in 2256 shows), the worst overshoot in counts and the median settling ratio
t/t_exact. Several files (e.g. two settings of one grid) are printed one after the other, each under its name.
Used for the drift tables of docs/compensation.md.
"""
import argparse
import json
import sys


def rows(doc, compensator):
    for v in doc["variants"]:
        s = v["sweep"]
        count_m = s["grid"]["encoder_resolution_m"]
        for c in s["by_delay"]:
            if c["name"] != compensator:
                continue
            a = c["all"]
            viol = c["violating_eq5_eq6"]["cases"]
            med = a["median_settling_ratio"]
            yield (f"{100 * v['drift_pos']:+.0f} / {100 * v['drift_neg']:+.0f} %", f"{v['ripple']:g}",
                   c["drive_delay_ticks"], viol, f"{100 * a['pass_fraction']:.2f} %",
                   f"{a['worst_overshoot_m'] / count_m:.2f}", "inf" if med is None else f"{med:.2f}", v["plant"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", help="axis-sim sweep --json outputs (default: stdin)")
    ap.add_argument("--compensator", default="proposed-sampled")
    args = ap.parse_args()
    docs = [(f, json.load(open(f))) for f in args.files] if args.files else [("stdin", json.load(sys.stdin))]
    for name, doc in docs:
        if len(docs) > 1:
            print(f"\n{name}:\n")
        print("| drift +x / -x | ripple | delay | violating Eqs. (5)/(6) | pass | worst overshoot (counts) "
              "| median t/t_exact | plant |")
        print("|---|---|---|---|---|---|---|---|")
        for r in rows(doc, args.compensator):
            print("| " + " | ".join(str(x) for x in r) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
