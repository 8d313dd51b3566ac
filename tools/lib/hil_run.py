"""The XY stage in the loop over CAN (run by tools/hil where vcan0, vcan1 and vcan2 exist): two sim-drive (the X and
Y servo drives, CiA 402 in cyclic synchronous torque mode, each on its own bus) and two axisd (the X and Y axis
controllers, nodes 1 and 2 on vcan0, each the CANopen master of its drive) run a move sequence sent through the
setpoint protocol: a square and point-to-point moves. Logs every tick of both axes, prints the metrics per move,
measures the drive buses' load and writes the plots (tools/plot/hil_plot.py).

With --track: the circle instead (issue 14; docs/tracking.md "Over CAN"): the drives and the axes are the XY
stage's (sim-drive --stage-axis, axisd --stage-axis), `axisctl --lockstep track` streams the circle to both nodes,
and the same circle runs in process with the CiA 402 path modelled (`axis-sim track --can-velocity-shift K
--drive-delay-ticks 1 --drive-rated-torque-mN 10000`: one tick of transport delay, docs/cia402.md, and the torque
in per mille of the drive's 10 N rated torque) to compare with per tick (also printed: without the rounding and
without either). Writes hil_track.csv, hil_track.json (axisctl's report, the comparison) and hil_track.png
(tools/plot/track_plot.py)."""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from axis_can import *  # noqa: E402,F403

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
AXES = {"X": (1, "vcan1"), "Y": (2, "vcan2")}  # axis -> (node on vcan0, its drive's bus)


def frame_bits_worst(n):
    """A classic 11-bit data frame of n bytes on the wire, with the interframe space and worst-case stuffing."""
    return 47 + 8 * n + (34 + 8 * n - 1) // 4


class BusCounter:
    """Counts the frames on a drive bus (every id, as a bus analyser would) and their worst-case bits."""

    def __init__(self, iface):
        self.bus = can.Bus(interface="socketcan", channel=iface, receive_own_messages=False)
        self.frames, self.bits, self.by_id = 0, 0, {}

    def drain(self):
        while True:
            m = self.bus.recv(timeout=0)
            if m is None:
                return
            if m.is_error_frame:
                continue
            self.frames += 1
            self.bits += frame_bits_worst(len(m.data))
            self.by_id[m.arbitration_id] = self.by_id.get(m.arbitration_id, 0) + 1

    def reset(self):
        self.drain()
        self.frames, self.bits, self.by_id = 0, 0, {}


class Stage:
    def __init__(self, b, log, after_step=None):
        self.b, self.log, self.after_step = b, log, after_step
        self.tick = {n: None for n, _ in AXES.values()}
        self.last = {}
        self.pending = {}

    def _take(self, m):
        d = decode(m)
        if d is None or d[0] not in self.tick:
            return
        node, kind, f = d
        if kind == "status":
            self.pending[node] = f
        elif kind == "motion" and node in self.pending:
            st = self.pending.pop(node)
            if self.tick[node] is not None and f["tick"] == self.tick[node] % 65536:
                return  # the pair that follows a SYNC's burst repeats its last tick
            t = (self.tick[node] or 0) + ((f["tick"] - (self.tick[node] or 0)) % 65536)
            self.tick[node] = t
            row = dict(node=node, tick=t, position=st["position"], state=st["state"], fault=st["fault"],
                       flags=st["flags"], velocity=f["velocity"], u=f["u"], u_c=f["u_c"])
            self.last[node] = row
            self.log.append(row)

    def step(self, n, timeout_s=60.0):
        """n ticks of both axes (one SYNC), and every tick's STATUS/MOTION pair."""
        want = {k: (t + n if t is not None else None) for k, t in self.tick.items()}
        self.b.send(sync(n))
        end = time.monotonic() + timeout_s
        while not all(self.tick[k] is not None and (want[k] is None or self.tick[k] >= want[k]) for k in self.tick):
            m = self.b.recv(timeout=max(0.0, end - time.monotonic()))
            if m is None:
                fail(f"no status from both axes within {timeout_s} s of a SYNC")
            self._take(m)
        m = self.b.recv(timeout=0.02)  # the pair that ends the burst
        while m is not None:
            self._take(m)
            m = self.b.recv(timeout=0.005)
        if self.after_step is not None:
            self.after_step()  # e.g. the bus counters: a socket queues only about 270 frames


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "hil"), help="output directory [build/hil]")
    ap.add_argument("--square-mm", type=float, default=1.0, help="side of the square, mm [1]")
    ap.add_argument("--moves-mm", default="0.1,0.5,1,2,5,10,20",
                    help="point-to-point moves, mm: each axis goes there and back [0.1,0.5,1,2,5,10,20]")
    ap.add_argument("--compensator", default="proposed-sampled", help="axisd --compensator [proposed-sampled]")
    ap.add_argument("--settle-ms", type=int, default=400, help="ticks to wait after the profiles end [400]")
    ap.add_argument("--no-plot", action="store_true", help="write the CSV and JSON only")
    ap.add_argument("--track", action="store_true",
                    help="instead of the square and the moves: the circle through axisctl --lockstep track on the XY "
                         "stage's axes, compared per tick with axis-sim track --drive-delay-ticks 1 "
                         "--drive-rated-torque-mN 10000")
    ap.add_argument("--radius-mm", type=float, default=2.0, help="--track: the circle's radius, mm [2]")
    ap.add_argument("--feed", type=float, default=2000.0, help="--track: the feed, mm/min [2000]")
    ap.add_argument("--max-difference", type=float, default=1.0,
                    help="--track: fail when the per-tick difference to axis-sim track exceeds this, counts [1]")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if args.track:
        return track(args)

    drives, axisds = [], []
    log = []
    results = []
    load = {}
    try:
        for name, (node, iface) in AXES.items():
            drives.append(SimDrive(node=1, lockstep=True, iface=iface))
        for name, (node, iface) in AXES.items():
            axisds.append(Axisd(node=node, lockstep=True, iface="vcan0", extra=(
                "--drive", "cia402", "--drive-iface", iface, "--drive-node", "1", "--compensator", args.compensator,
                "--status-rate", "1000", "--setpoint-timeout", "0")))
        counters = {iface: BusCounter(iface) for _, iface in AXES.values()}
        with bus() as b:
            for a in axisds:
                a.wait_ready(b)
            st = Stage(b, log, after_step=lambda: [c.drain() for c in counters.values()])
            st.step(1)
            for node, _ in AXES.values():
                request(b, msg(node, ENABLE), node=node)
            for _ in range(200):
                st.step(1)
                if all(st.last[n]["state"] == 1 for n, _ in AXES.values()):
                    break
            else:
                fail(f"the axes did not enable: {st.last}")
            for c in counters.values():
                c.reset()
            t_load0 = {n: st.tick[n] for n in st.tick}

            s = round(args.square_mm * 1000)
            plan = [("square", (s, 0)), ("square", (s, s)), ("square", (0, s)), ("square", (0, 0))]
            for mm in [float(x) for x in args.moves_mm.split(",") if x]:
                c = round(mm * 1000)
                plan += [(f"ptp {mm:g} mm", (c, c // 2)), (f"ptp {mm:g} mm back", (0, 0))]
            for label, (tx, ty) in plan:
                first = dict(st.tick)
                starts = {n: st.last[n]["position"] for n, _ in AXES.values()}
                for (node, _), target in zip(AXES.values(), (tx, ty)):
                    r = request(b, move(node, target), node=node)
                    if r[1] != "ack":
                        fail(f"MOVE {target} to node {node} refused: {r}")
                quiet = 0
                for _ in range(2000):
                    st.step(10)
                    busy = any(st.last[n]["flags"] & 0x01 for n, _ in AXES.values())
                    quiet = 0 if busy else quiet + 10
                    if quiet >= args.settle_ms:
                        break
                for (name, (node, _)), target in zip(AXES.items(), (tx, ty)):
                    rows = [r for r in log if r["node"] == node and r["tick"] > first[node]]
                    results.append(metrics(label, name, node, starts[node], target, rows))
            for c in counters.values():
                c.drain()
            ticks = st.tick[1] - t_load0[1]
            for iface, c in counters.items():
                load[iface] = dict(ticks=ticks, frames=c.frames, frames_per_tick=c.frames / max(1, ticks),
                                   bits_per_s_at_1kHz=c.bits / max(1, ticks) * 1000.0,
                                   load_percent_of_1Mbit=c.bits / max(1, ticks) * 1000.0 / 1e6 * 100.0,
                                   frames_by_id={f"0x{k:03X}": v for k, v in sorted(c.by_id.items())})
            for node, _ in AXES.values():
                request(b, msg(node, DISABLE), node=node)
    finally:
        for a in axisds:
            a.stop()
        for d in drives:
            d.stop()

    with open(os.path.join(args.out, "hil_log.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(log[0].keys()))
        w.writeheader()
        w.writerows(log)
    summary = dict(moves=results, drive_bus_load=load, mode="lockstep", compensator=args.compensator)
    with open(os.path.join(args.out, "hil_metrics.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(f"{'move':<18} {'axis':<4} {'target':>8} {'final':>8} {'error':>6} {'overshoot':>9} {'settle ms':>9} "
          f"{'max |u_c| N':>11}")
    for r in results:
        print(f"{r['move']:<18} {r['axis']:<4} {r['target_counts']:>8} {r['final_counts']:>8} {r['error_counts']:>6} "
              f"{r['overshoot_counts']:>9} {r['settling_ms'] if r['settling_ms'] is not None else '-':>9} "
              f"{r['max_abs_u_c_N']:>11.2f}")
    for iface, l in load.items():
        print(f"drive bus {iface}: {l['frames_per_tick']:.2f} frames per tick, {l['bits_per_s_at_1kHz']/1e3:.1f} "
              f"kbit/s at 1 kHz (worst-case stuffing) = {l['load_percent_of_1Mbit']:.1f} % of 1 Mbit/s")
    bad = [r for r in results if abs(r["error_counts"]) > 1]
    if not args.no_plot:
        subprocess.run([sys.executable, os.path.join(ROOT, "tools", "plot", "hil_plot.py"), args.out], check=False)
    print(f"hil: {len(results)} axis moves, {len(bad)} not within one count of their target; output in {args.out}")
    return 1 if bad else 0


TRACK_START = 10  # axisctl track --start-after = axis-sim track --start-tick
RATED_TORQUE_MN = 10000  # sim-drive's 0x6076: the master sends per mille of it, 0.01 N


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        fail(f"{' '.join(cmd)} exited with {r.returncode}:\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
    return r


def compare(can_rows, origin, sim_file, count_m, shift=0):
    """The largest per-tick difference (counts) of axisctl's positions from axis-sim track's: axisctl's sample of
    relative tick j (t_s = (j - START) ms) against axis-sim's row j - 1 + shift (row i is recorded before tick i +
    1). Returns ({axis: (difference, tick)}, ticks compared, [per-tick rows])."""
    sim = list(csv.DictReader(open(sim_file)))
    worst = {"x": (0.0, 0), "y": (0.0, 0)}
    n, series = 0, []
    for r in can_rows:
        j = round(float(r["t_s"]) * 1000) + TRACK_START
        i = j - 1 + shift
        if i < 0 or i >= len(sim):
            continue
        n += 1
        d = {}
        for a in "xy":
            d[a] = (int(r[f"{a}_counts"]) - origin[a]) - float(sim[i][f"{a}_m"]) / count_m
            if abs(d[a]) > abs(worst[a][0]):
                worst[a] = (d[a], j)
        series.append((j, i, d))
    return worst, n, series


def track(args):
    """The circle over CAN in lock-step on the XY stage in the loop, against axis-sim track in process."""
    path = ["--radius", f"{args.radius_mm:g}", "--feed", f"{args.feed:g}"]
    drives, axisds = [], []
    can_csv = os.path.join(args.out, "hil_track_can.csv")
    try:
        for name, (node, iface) in AXES.items():
            drives.append(SimDrive(node=1, lockstep=True, iface=iface, extra=("--stage-axis", name.lower())))
        for name, (node, iface) in AXES.items():
            axisds.append(Axisd(node=node, lockstep=True, iface="vcan0", extra=(
                "--drive", "cia402", "--drive-iface", iface, "--drive-node", "1", "--compensator", args.compensator,
                "--stage-axis", name.lower())))
        with bus() as b:
            for a in axisds:
                a.wait_ready(b)
        t0 = time.monotonic()
        r = run([os.path.join(BIN, "axisctl"), "--iface", "vcan0", "--lockstep", "--timeout", "10", "track", *path,
                 "--start-after", str(TRACK_START), "--csv", can_csv, "--json"])
        can_s = time.monotonic() - t0
        rep = json.loads(r.stdout)
    finally:
        for a in axisds:
            a.stop()
        for d in drives:
            d.stop()
    shift, count = rep["velocity_shift"], rep["count_m"]
    origin = rep["origin_counts"]
    rows = list(csv.DictReader(open(can_csv)))
    axis_sim = os.path.join(BIN, "axis-sim")
    sims = {}
    variants = (("model", ["--drive-delay-ticks", "1", "--drive-rated-torque-mN", str(RATED_TORQUE_MN)]),
                ("delay1", ["--drive-delay-ticks", "1"]), ("delay0", []))
    for key, extra in variants:
        f = os.path.join(args.out, f"hil_track_sim_{key}.csv")
        out = run([axis_sim, "track", *path, "--compensator", args.compensator, "--can-velocity-shift", str(shift),
                   "--start-tick", str(TRACK_START), "--csv", f, "--json", *extra])
        sims[key] = (f, json.loads(out.stdout))
    cmp = {}
    extra_of = dict(variants)
    for key, (f, srep) in sims.items():
        worst, n, _ = compare(rows, origin, f, count)
        cmp[key] = dict(max_difference_counts={a: round(worst[a][0], 3) for a in "xy"},
                        at_tick={a: worst[a][1] for a in "xy"}, ticks_compared=n, options=" ".join(extra_of[key]),
                        circularity_counts=srep["circularity_m"] / count, max_glitch_counts=srep["max_glitch_m"] / count)
    # The plot's CSV: axisctl's samples with the reference of the in-process run (the same setpoints).
    sim_rows = list(csv.DictReader(open(sims["model"][0])))
    plot_csv = os.path.join(args.out, "hil_track.csv")
    with open(plot_csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "x_ref_m", "x_m", "y_ref_m", "y_m", "ux", "ufx", "ucx", "uy", "ufy", "ucy", "tick_x",
                    "tick_y"])
        for r in rows:
            i = round(float(r["t_s"]) * 1000) + TRACK_START - 1
            if not 0 <= i < len(sim_rows):
                continue
            s = sim_rows[i]
            w.writerow([r["t_s"], s["x_ref_m"], (int(r["x_counts"]) - origin["x"]) * count, s["y_ref_m"],
                        (int(r["y_counts"]) - origin["y"]) * count, r["ux"], "nan", r["ucx"], r["uy"], "nan", r["ucy"],
                        r["tick_x"], r["tick_y"]])
    d1 = cmp["model"]["max_difference_counts"]
    worst = max(abs(d1["x"]), abs(d1["y"]))
    summary = dict(mode="lockstep", transport="can-lockstep, CiA 402 drives", compensator=args.compensator,
                   radius_mm=args.radius_mm, feed_mm_per_min=args.feed, wall_s=round(can_s, 1), axisctl=rep,
                   in_process=cmp, checked="model",
                   max_difference_counts=round(worst, 3), within=worst <= args.max_difference)
    with open(os.path.join(args.out, "hil_track.json"), "w") as f:
        json.dump(summary, f, indent=1)
    g = {f"{gl['angle_deg']}": round(gl["height_m"] / count, 1) for gl in rep.get("glitches", [])}
    print(f"hil track: circle r {args.radius_mm:g} mm, {args.feed:g} mm/min, {args.compensator}, over CAN in "
          f"lock-step through the CiA 402 drives ({can_s:.1f} s wall, {rep['samples']} samples)")
    print(f"  streams started on tick {rep['first_stream_tick']['x']} (x) and {rep['first_stream_tick']['y']} (y) "
          f"after the releasing SYNC, MOTION ticks {rep['first_stream_motion_tick']['x']} and "
          f"{rep['first_stream_motion_tick']['y']}: {'the same tick' if rep['same_start_tick'] else 'NOT the same'}")
    print(f"  circularity {rep['circularity_m'] / count:.1f} counts, max glitch {rep['max_glitch_m'] / count:.1f} "
          f"counts (per reversal, deg: counts {g}), RMS contour error {rep['rms_contour_error_m'] / count:.2f}, "
          f"max {rep['max_contour_error_m'] / count:.2f} counts")
    for k, v in cmp.items():
        print(f"  vs axis-sim track {v['options'] or '(no delay, exact torque)'}{' (checked)' if k == 'model' else ''}: "
              f"circularity {v['circularity_counts']:.1f}, "
              f"max glitch {v['max_glitch_counts']:.1f} counts; per-tick difference max x "
              f"{v['max_difference_counts']['x']:+.3f} (tick {v['at_tick']['x']}), y "
              f"{v['max_difference_counts']['y']:+.3f} (tick {v['at_tick']['y']}) counts over {v['ticks_compared']} "
              f"ticks")
    if not args.no_plot:  # track_plot.py takes axisctl's report (axis-sim track's fields)
        rep_file = os.path.join(args.out, "hil_track_report.json")
        with open(rep_file, "w") as f:  # the title's words: what ran
            json.dump(dict(rep, plant="XY stage (sim-drive, CiA 402)", numeric="CAN lock-step"), f)
        subprocess.run([sys.executable, os.path.join(ROOT, "tools", "plot", "track_plot.py"), "--csv", plot_csv,
                        "--json", rep_file, "--out", os.path.join(args.out, "hil_track.png")], check=False)
    ok = summary["within"] and rep["same_start_tick"]
    print(f"hil track: {'ok' if ok else 'FAILED'}: max per-tick difference {worst:.3f} counts (limit "
          f"{args.max_difference:g}); output in {args.out}")
    return 0 if ok else 1


def metrics(label, axis, node, start, target, rows):
    """Final error, overshoot past the target (counts, in the move's direction), settling time to within one
    count for good, and the largest command."""
    direction = 1 if target >= start else -1
    final = rows[-1]["position"] if rows else start
    over = max([0] + [direction * (r["position"] - target) for r in rows])
    settle = None
    for i in range(len(rows) - 1, -1, -1):
        if abs(rows[i]["position"] - target) > 1:
            settle = rows[i + 1]["tick"] - rows[0]["tick"] if i + 1 < len(rows) else None
            break
    else:
        settle = 0
    return dict(move=label, axis=axis, node=node, start_counts=start, target_counts=target, final_counts=final,
                error_counts=final - target, overshoot_counts=over, settling_ms=settle,
                max_abs_u_c_N=max([0.0] + [abs(r["u_c"]) for r in rows]))


if __name__ == "__main__":
    sys.exit(main())
