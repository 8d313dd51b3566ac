"""The XY stage in the loop over CAN (run by tools/hil where vcan0, vcan1 and vcan2 exist): two sim-drive (the X and
Y servo drives, CiA 402 in cyclic synchronous torque mode, each on its own bus) and two axisd (the X and Y axis
controllers, nodes 1 and 2 on vcan0, each the CANopen master of its drive) run a move sequence sent through the
setpoint protocol: a square and point-to-point moves. Logs every tick of both axes, prints the metrics per move,
measures the drive buses' load and writes the plots (tools/plot/hil_plot.py)."""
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
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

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
