#!/usr/bin/env python3
"""docs/tracking.md's table: `axis-sim track --json` per compensator, feed, radius and plant; prints Markdown.

usage: tools/plot/track_table.py [--axis-sim build/host/bin/axis-sim] [--out FILE.json] [-- EXTRA AXIS-SIM ARGS]
Each cell is "glitch / circularity" in encoder counts (the largest of the four reversals' glitch heights).
"""
import argparse
import json
import subprocess
import sys

COMPENSATORS = ["none", "conventional", "kubo", "proposed", "proposed-sampled"]
FEEDS = [100, 500, 2000, 5000]
RADII = [5, 25]
PLANTS = ["rigid", "two-mass"]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--axis-sim", default="build/host/bin/axis-sim")
    ap.add_argument("--out", default="")
    ap.add_argument("extra", nargs="*")
    a = ap.parse_args()
    results = []
    for plant in PLANTS:
        for radius in RADII:
            for comp in COMPENSATORS:
                for feed in FEEDS:
                    cmd = [a.axis_sim, "track", "--json", "--compensator", comp, "--radius", str(radius), "--feed",
                           str(feed), "--plant", plant] + a.extra
                    p = subprocess.run(cmd, capture_output=True, text=True)
                    if p.returncode not in (0, 3):
                        sys.exit("failed: %s\n%s" % (" ".join(cmd), p.stderr))
                    j = json.loads(p.stdout)
                    results.append(j)
                    print("%s r=%g %s %g: %.1f / %.1f" % (plant, radius, comp, feed, j["max_glitch_m"] / j["count_m"],
                                                         j["circularity_m"] / j["count_m"]), file=sys.stderr)
    if a.out:
        with open(a.out, "w") as f:
            json.dump(results, f, indent=1)
    for plant in PLANTS:
        for radius in RADII:
            print("\n%s plant, radius %g mm: glitch / circularity (counts)\n" % (plant, radius))
            print("| compensator | " + " | ".join("%g mm/min" % f for f in FEEDS) + " |")
            print("|---|" + "---|" * len(FEEDS))
            for comp in COMPENSATORS:
                cells = []
                for feed in FEEDS:
                    j = next(r for r in results if r["plant"] == plant and abs(r["radius_m"] * 1e3 - radius) < 1e-9
                             and r["compensator"] == comp and abs(r["feed_mm_per_min"] - feed) < 1e-9)
                    c = j["count_m"]
                    fault = "" if j["fault"]["x"] == "none" and j["fault"]["y"] == "none" else " (fault)"
                    cells.append("%.1f / %.1f%s" % (j["max_glitch_m"] / c, j["circularity_m"] / c, fault))
                print("| %s | %s |" % (comp, " | ".join(cells)))


if __name__ == "__main__":
    main()
