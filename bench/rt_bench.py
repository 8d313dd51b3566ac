"""axisd's real-time loop against what the host itself allows: cyclictest (Debian's rt-tests, SCHED_FIFO, 1 kHz,
the same priority as axisd) and axisd (real time, 1 kHz, the shipped law on the simulated plant, no CAN bus:
--iface none, so that the figure is the loop's scheduling, not the bus) run side by side on the same host for the
same duration. Prints mean, p99 and max wake-up lateness of both, axisd's overruns, and the ratios axisd/cyclictest.
usage: /usr/bin/python3 bench/rt_bench.py [--duration S] [--json] [--axisd PATH]"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def percentile_from_hist(hist, p):
    items = sorted((int(k), v) for k, v in hist.items())
    total = sum(v for _, v in items)
    if total == 0:
        return 0.0
    want, seen = p / 100.0 * total, 0
    for us, v in items:
        seen += v
        if seen >= want:
            return float(us)
    return float(items[-1][0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=int, default=20, help="seconds each runs, side by side [20]")
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    ap.add_argument("--axisd", default=os.path.join(ROOT, "build", "host", "bin", "axisd"), help="axisd binary")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp()
    ct_json, ax_json = os.path.join(tmp, "cyclictest.json"), os.path.join(tmp, "axisd.json")
    ct = subprocess.Popen(["cyclictest", "-t1", "-p80", "-i1000", "-m", "-q", f"-D{args.duration}", "-h", "100000",
                           f"--json={ct_json}"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    ax = subprocess.Popen([args.axisd, "--iface", "none", "--duration", str(args.duration), "--stats-json", ax_json,
                           "--quiet"], stderr=subprocess.PIPE, text=True)
    ax_err = ax.communicate(timeout=args.duration + 60)[1]
    ct_err = ct.communicate(timeout=args.duration + 60)[1]
    if ct.returncode != 0 or not os.path.exists(ct_json):
        sys.exit(f"rt_bench: cyclictest failed ({ct.returncode}): {ct_err.strip()} (needs rt-tests, and root or "
                 f"CAP_SYS_NICE for SCHED_FIFO)")
    if ax.returncode != 0:
        sys.exit(f"rt_bench: axisd failed ({ax.returncode}): {ax_err.strip()}")
    c = json.load(open(ct_json))["thread"]["0"]
    a = json.load(open(ax_json))
    fifo_warning = "SCHED_FIFO not permitted" in ax_err
    out = dict(
        duration_s=args.duration,
        cyclictest=dict(cycles=c["cycles"], mean_us=c["avg"], p99_us=percentile_from_hist(c["histogram"], 99.0),
                        max_us=float(c["max"])),
        axisd=dict(ticks=a["ticks"], mean_us=a["mean_lateness_us"], p99_us=a["p99_lateness_us"],
                   max_us=a["max_lateness_us"], overruns=a["overruns"], late_ticks=a["late_ticks"],
                   resyncs=a["resyncs"], sched_fifo=not fifo_warning))
    for k in ("mean_us", "p99_us", "max_us"):
        base = out["cyclictest"][k]
        out.setdefault("ratio", {})[k] = out["axisd"][k] / base if base > 0 else None
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"1 kHz, {args.duration} s side by side, SCHED_FIFO priority 80 (axisd: "
          f"{'yes' if out['axisd']['sched_fifo'] else 'NOT PERMITTED'})")
    print(f"{'':12} {'mean us':>9} {'p99 us':>9} {'max us':>9}")
    for name in ("cyclictest", "axisd"):
        r = out[name]
        print(f"{name:12} {r['mean_us']:>9.1f} {r['p99_us']:>9.1f} {r['max_us']:>9.1f}")
    rr = out["ratio"]
    print(f"{'ratio':12} {rr['mean_us'] or 0:>9.2f} {rr['p99_us'] or 0:>9.2f} {rr['max_us'] or 0:>9.2f}")
    print(f"axisd: {out['axisd']['ticks']} ticks, {out['axisd']['overruns']} overruns (work past the next deadline), "
          f"{out['axisd']['late_ticks']} ticks woken more than a period late, {out['axisd']['resyncs']} resyncs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
