#!/usr/bin/env python3
"""The circular test's plot for `axis-sim track --plot` (docs/tracking.md).

Left: the radial deviation r - R over the angle, magnified about the nominal circle as a ballbar report draws it
(the nominal circle is the dashed ring; the radial scale is in encoder counts). Right: at one reversal of each axis,
the axis's reference and position (counts, relative to the reversal) and its commands u, u_f, u_c (N) over time.
For square and CSV paths: the path and the tool's deviation from it, magnified.
"""
import argparse
import csv
import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0].keys()}


def reversal_index(ref, lo, hi):
    """The sample in [lo, hi) nearest the middle at which the reference's direction changes."""
    best = None
    mid = (lo + hi) // 2
    for i in range(max(lo, 1), hi - 1):
        if (ref[i] - ref[i - 1]) * (ref[i + 1] - ref[i]) < 0 or (ref[i] == ref[i - 1] and ref[i + 1] != ref[i]):
            if best is None or abs(i - mid) < abs(best - mid):
                best = i
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--json", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--measure-begin", type=int, default=0)
    ap.add_argument("--measure-end", type=int, default=-1)
    ap.add_argument("--window-ms", type=float, default=0.0, help="half-width of the reversal panels (0: automatic)")
    a = ap.parse_args()
    s = read(a.csv)
    rep = json.load(open(a.json))
    count = rep["count_m"]
    lo, hi = a.measure_begin, (a.measure_end if a.measure_end > 0 else len(s["t_s"]))
    fig = plt.figure(figsize=(14, 7.5))
    title = "%s, %s plant, %s, %s, feed %g mm/min" % (rep["path"], rep["plant"], rep["compensator"], rep["numeric"],
                                                     rep["feed_mm_per_min"])
    if rep["path"] == "circle":
        R = rep["radius_m"]
        cx = -R * math.cos(math.radians(rep["start_angle_deg"]))
        cy = -R * math.sin(math.radians(rep["start_angle_deg"]))
        ang, dev = [], []
        for i in range(lo, hi):
            dx, dy = s["x_m"][i] - cx, s["y_m"][i] - cy
            ang.append(math.atan2(dy, dx))
            dev.append((math.hypot(dx, dy) - R) / count)
        span = max(5.0, max(abs(d) for d in dev)) * 1.1
        axp = fig.add_subplot(1, 2, 1, projection="polar")
        axp.plot(ang, dev, lw=0.8, color="tab:red", label="r - R")
        axp.plot([i * 2 * math.pi / 360 for i in range(361)], [0.0] * 361, "k--", lw=0.8, label="nominal")
        axp.set_rorigin(-2.0 * span)
        axp.set_ylim(-span, span)
        axp.set_title("radial deviation (counts; radius %g mm)\ncircularity %.1f counts, max glitch %.1f counts"
                      % (R * 1e3, rep["circularity_m"] / count, rep["max_glitch_m"] / count), fontsize=10)
        axp.legend(loc="lower left", fontsize=8)
    else:
        axp = fig.add_subplot(1, 2, 1)
        axp.plot([v * 1e3 for v in s["x_ref_m"][lo:hi]], [v * 1e3 for v in s["y_ref_m"][lo:hi]], "k--", lw=0.8,
                 label="reference")
        axp.plot([v * 1e3 for v in s["x_m"][lo:hi]], [v * 1e3 for v in s["y_m"][lo:hi]], lw=0.8, label="tool")
        axp.set_aspect("equal")
        axp.set_xlabel("x (mm)")
        axp.set_ylabel("y (mm)")
        axp.set_title("RMS contour error %.1f counts, max %.1f" % (rep["rms_contour_error_m"] / count,
                                                                 rep["max_contour_error_m"] / count), fontsize=10)
        axp.legend(fontsize=8)
    # One reversal per axis.
    for row, ax_name in enumerate(("x", "y")):
        ref, pos = s[ax_name + "_ref_m"], s[ax_name + "_m"]
        i = reversal_index(ref, lo, hi)
        ay = fig.add_subplot(4, 2, 2 + 4 * row)
        au = fig.add_subplot(4, 2, 4 + 4 * row, sharex=ay)
        if i is None:
            ay.set_title("%s: no reversal in the measured part" % ax_name, fontsize=9)
            continue
        dt = s["t_s"][1] - s["t_s"][0]
        w = int((a.window_ms * 1e-3 if a.window_ms > 0 else 0.06) / dt)
        j0, j1 = max(0, i - w), min(len(ref), i + 3 * w)
        t = [(s["t_s"][j] - s["t_s"][i]) * 1e3 for j in range(j0, j1)]
        ay.plot(t, [(ref[j] - ref[i]) / count for j in range(j0, j1)], "k--", lw=0.8, label=ax_name + "_ref")
        ay.plot(t, [(pos[j] - ref[i]) / count for j in range(j0, j1)], lw=0.9, label=ax_name)
        ay.set_ylabel("counts")
        ae = ay.twinx()
        ae.plot(t, [(ref[j] - pos[j]) / count for j in range(j0, j1)], color="tab:red", lw=0.7, label="error")
        ae.set_ylabel("error (counts)", color="tab:red")
        ay.set_title("%s at its reversal (t = %.3f s)" % (ax_name, s["t_s"][i]), fontsize=9)
        ay.legend(fontsize=7, loc="upper right")
        for key, lab in (("u", "u"), ("uf", "u_f"), ("uc", "u_c")):
            au.plot(t, [s[key + ax_name][j] for j in range(j0, j1)], lw=0.8, label=lab)
        au.set_ylabel("N")
        au.set_xlabel("t - t_reversal (ms)")
        au.legend(fontsize=7, loc="upper right", ncol=3)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
