#!/usr/bin/env python3
"""The friction table's calibration pass over random plants: `axis-sim friction-map --json` per plant.

usage: bench/friction_map_bench.py [--seed S] [--plants N] [--torque-noise N] [--axis-sim PATH] [-- EXTRA AXIS-SIM ARGS]

Each plant draws fc+ in 5..10 N, fs/fc 1.1..2.3, -x scaled by 0.85..1.15, a position ripple of 5..20 % with a
period of 10..40 mm, J 1.5..3 kg, B 0.5..5 N*s/m, a Stribeck velocity of 1, 3 or 10 mm/s, the table's start
(its 50 nodes every mm) 20..30 mm below the start position, the drive delay 0 or 1 and its own disturbance seed.
Prints how many plants the pass calibrated within 5 % at every node (f_s and f_c per direction against the plant's
true friction there), the worst and median errors per quantity, the pass's time and travel (docs/compensation.md,
"The friction table").
"""
import argparse
import json
import random
import statistics
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--plants", type=int, default=100)
    ap.add_argument("--torque-noise", type=float, default=0.2, help="the drive's force noise, N per tick")
    ap.add_argument("--axis-sim", default="build/host/bin/axis-sim")
    ap.add_argument("extra", nargs="*", help="more axis-sim parameters (after --), e.g. --cogging 1")
    args = ap.parse_args()
    random.seed(args.seed)
    rows = []
    for k in range(args.plants):
        fcp = random.uniform(5, 10)
        fsp = fcp * random.uniform(1.1, 2.3)
        a = random.uniform(0.85, 1.15)
        fcn = fcp * a
        fsn = max(fsp * a * random.uniform(0.95, 1.05), fcn * 1.05)
        per = random.uniform(0.01, 0.04)
        rip = random.uniform(0.05, 0.2)
        J = random.uniform(1.5, 3)
        B = random.uniform(0.5, 5)
        vs = random.choice([1e-3, 3e-3, 1e-2])
        start = random.randint(-30000, -20000)
        d = random.choice([0, 1])
        cmd = [args.axis_sim, "friction-map", "--json", f"--fs-pos={fsp}", f"--fs-neg={fsn}", f"--fc-pos={fcp}",
               f"--fc-neg={fcn}", f"--friction-position-period={per}", f"--friction-position-ripple={rip}", f"--J={J}",
               f"--B={B}", f"--stribeck-velocity={vs}", "--map-start", str(start * 1e-6), f"--drive-delay-ticks={d}",
               f"--disturbance-seed={k + 1}", f"--torque-noise={args.torque_noise}"] + args.extra
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            rows.append({"k": k, "err": r.stderr.strip()})
            continue
        j = json.loads(r.stdout)
        j["k"] = k
        rows.append(j)
    ok = [r for r in rows if "worst_pct" in r]
    if not ok:
        print("no plant calibrated", file=sys.stderr)
        return 1
    w = sorted(max(r["worst_pct"].values()) for r in ok)
    print(f"friction-map over {args.plants} random plants (seed {args.seed}, torque noise {args.torque_noise} N"
          f"{', ' + ' '.join(args.extra) if args.extra else ''}): {len(ok)} calibrated, "
          f"{sum(x <= 5 for x in w)} within 5 % at every node; worst node {w[-1]:.2f} %, "
          f"95th percentile {w[max(0, int(0.95 * len(w)) - 1)]:.2f} %, median {statistics.median(w):.2f} %")
    for q in ("fs_pos", "fs_neg", "fc_pos", "fc_neg"):
        v = [r["worst_pct"][q] for r in ok]
        print(f"  {q}: worst {max(v):.2f} %, median of the plants' worst {statistics.median(v):.2f} %")
    print(f"  time {min(r['duration_s'] for r in ok):.1f}..{max(r['duration_s'] for r in ok):.1f} s, travel "
          f"{1e3 * min(r['travel_m'] for r in ok):.1f}..{1e3 * max(r['travel_m'] for r in ok):.1f} mm, "
          f"ramps repeated {sum(r['repeated'] for r in ok)}")
    for r in rows:
        if "err" in r:
            print(f"  plant {r['k']}: {r['err']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
