#!/usr/bin/python3
"""CAN benchmark of axisd over a (virtual) CAN interface: setpoint-to-first-tick latency and frame throughput.

1. Latency: axisd runs in real time; node 1 is enabled; N MOVE frames (targets alternating 0 and 100 counts) are
   sent at random phases relative to the 1 kHz tick (1-5 ms random sleeps). axisd's --stats-json gives, per MOVE,
   the time from the frame's kernel receive timestamp to the start of the tick that first used it. The host side
   measures MOVE -> ACK (both kernel timestamps on this side): axisd sends the ACK while polling, just before that
   very tick, so the two should agree to within the poll's cost.
2. Throughput: idle runs (no load) before and after, then floods of node 1 at a series of offered rates, for
   HOST_HEARTBEAT (handled, never answered: the receive path alone) and GET_PARAM (each answered by PARAM_VALUE:
   receive and transmit). Each run is one axisd --duration run with a 2 s flood in its middle. A paced sender
   (a raw socket, on the absolute clock) offers a rate; "max" is cangen -g 0. The rate sent is measured: the
   interface's tx_packets minus axisd's own frames, over the flood's length.
   A rate is accepted "without dropping a tick" (ok) when no frame was lost (every frame sent was handled:
   bus_rx_dropped 0, no kernel backlog drop) and the run has no more resyncs, missing ticks (scheduled minus run)
   and late ticks (started > 1 period late) than the worst idle run. strict_ok also wants 0 resyncs and 0
   missing ticks: the same test on a host whose idle runs are clean. Also reported: the largest rate without a
   lost frame, ticks aside (the figure that an emulated VM, whose idle runs already drop ticks, can still give).

Needs python-can (Debian's python3-can: run with /usr/bin/python3), can-utils (cangen), and a CAN interface
(vcan0). Where the kernel has no CAN: tools/vcan-vm -t 900 -- /usr/bin/python3 bench/can_bench.py
"""

import argparse
import json
import os
import platform
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time

try:
    import can
except ImportError:
    sys.exit("can_bench: python-can is missing: run with /usr/bin/python3 (Debian's python3-can)")

NODE = 1
PERIOD_US = 1000.0


def can_id(node, cmd):
    return node << 5 | cmd


ENABLE, MOVE, GET_PARAM, HOST_HEARTBEAT = 0x01, 0x04, 0x06, 0x07
STATUS, ACK = 0x10, 0x15


def percentile(values, p):
    """Nearest-rank percentile, as axisd's stats.cpp computes it."""
    if not values:
        return 0.0
    v = sorted(values)
    i = max(0, min(len(v) - 1, -(-len(v) * p // 100) - 1))
    return float(v[int(i)])


def read_counter(iface, name):
    with open(f"/sys/class/net/{iface}/statistics/{name}") as f:
        return int(f.read())


def backlog_drops():
    """Frames dropped by the kernel's per-CPU receive backlog (vcan delivers through it), all CPUs."""
    with open("/proc/net/softnet_stat") as f:
        return sum(int(line.split()[1], 16) for line in f if line.strip())


class Axisd:
    """axisd in real time as a child process, with its --stats-json in a temporary directory."""

    def __init__(self, path, iface, tmpdir, extra):
        self.stats_path = os.path.join(tmpdir, f"stats-{time.monotonic_ns()}.json")
        cmd = [path, "--iface", iface, "--node", str(NODE), "--quiet", "--stats-json", self.stats_path] + extra
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def wait_up(self, bus, timeout_s=20.0):
        """Until the node's first STATUS frame: its loop runs."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"axisd exited with {self.proc.returncode}: {self.proc.stderr.read().strip()}")
            m = bus.recv(0.1)
            if m is not None and m.arbitration_id == can_id(NODE, STATUS):
                return
        raise RuntimeError("axisd sent no STATUS frame")

    def stop(self, timeout_s=60.0):
        """SIGTERM (when still running), then its statistics."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise RuntimeError("axisd did not stop within %g s of SIGTERM: a hang" % timeout_s)
        err = self.proc.stderr.read().strip()
        if self.proc.returncode != 0:
            raise RuntimeError(f"axisd exited with {self.proc.returncode}: {err}")
        with open(self.stats_path) as f:
            return json.load(f)


def open_bus(iface, ids, own=False):
    filters = [{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in ids]
    return can.interface.Bus(channel=iface, interface="socketcan", can_filters=filters, receive_own_messages=own)


def wait_for(bus, pred, timeout_s):
    end = time.monotonic() + timeout_s
    while True:
        left = end - time.monotonic()
        if left <= 0:
            return None
        m = bus.recv(left)
        if m is not None and pred(m):
            return m


def bench_latency(a, tmpdir):
    ids = [can_id(NODE, STATUS), can_id(NODE, ACK), can_id(NODE, MOVE)]
    bus = open_bus(a.iface, ids, own=True)
    d = Axisd(a.axisd, a.iface, tmpdir, ["--setpoint-timeout", "0"])
    host_us = []
    lost_acks = 0
    rng = random.Random(a.seed)
    try:
        d.wait_up(bus)
        bus.send(can.Message(arbitration_id=can_id(NODE, ENABLE), data=b"", is_extended_id=False))
        if wait_for(bus, lambda m: m.arbitration_id == can_id(NODE, ACK) and m.data[:1] == bytes([ENABLE]), 5) is None:
            raise RuntimeError("no ACK to ENABLE")
        for i in range(a.moves):
            time.sleep(rng.uniform(0.001, 0.005))
            target = 0 if i % 2 else 100
            bus.send(can.Message(arbitration_id=can_id(NODE, MOVE), data=target.to_bytes(4, "little", signed=True),
                                 is_extended_id=False))
            echo = wait_for(bus, lambda m: m.arbitration_id == can_id(NODE, MOVE), 2)
            ack = wait_for(bus, lambda m: m.arbitration_id == can_id(NODE, ACK) and m.data[:1] == bytes([MOVE]), 2)
            if echo is None or ack is None:
                lost_acks += 1
                continue
            host_us.append((ack.timestamp - echo.timestamp) * 1e6)
    finally:
        bus.shutdown()
        s = d.stop()
    return {
        "moves_sent": a.moves,
        "moves_measured": s["moves"],
        "median_us": s["latency_median_us"],
        "p99_us": s["latency_p99_us"],
        "max_us": s["latency_max_us"],
        "median_ticks": s["latency_median_ticks"],
        "p99_ticks": s["latency_p99_ticks"],
        "max_ticks": round(s["latency_max_us"] / PERIOD_US, 2),
        "host_move_to_ack": {
            "n": len(host_us),
            "missing": lost_acks,
            "median_us": round(percentile(host_us, 50), 1),
            "p99_us": round(percentile(host_us, 99), 1),
            "max_us": round(percentile(host_us, 100), 1),
            "mean_us": round(statistics.fmean(host_us), 1) if host_us else 0.0,
        },
        "ticks": s["ticks"],
        "late_ticks": s["late_ticks"],
        "resyncs": s["resyncs"],
        "max_lateness_us": s["max_lateness_us"],
    }


def flood_frame(kind):
    """(id, data) of a flood frame: HOST_HEARTBEAT (DLC 0) or GET_PARAM of param 0, kp (DLC 1)."""
    return (can_id(NODE, HOST_HEARTBEAT), b"") if kind == "heartbeat" else (can_id(NODE, GET_PARAM), b"\x00")


def paced_send(iface, ident, data, rate, seconds):
    """Sends ident/data at rate frames/s for seconds on a raw CAN socket, paced on the absolute clock: each
    wake-up sends what is due, so a coarse sleep (an emulated VM's) costs smoothness, not the average rate.
    Returns the frames sent (ENOBUFS: retried)."""
    import socket
    import struct
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.bind((iface,))
    frame = struct.pack("=IB3x8s", ident, len(data), data.ljust(8, b"\x00"))
    sent = 0
    t0 = time.monotonic()
    while True:
        elapsed = time.monotonic() - t0
        if elapsed >= seconds:
            break
        due = min(int(rate * elapsed) + 1, sent + max(1, int(rate * 0.01)))  # at most 10 ms' worth per wake-up
        while sent < due:
            try:
                s.send(frame)
                sent += 1
            except OSError:  # ENOBUFS: the queue is full; the next wake-up retries
                break
        time.sleep(0.0005)
    s.close()
    return sent


def run_load(a, tmpdir, kind, rate):
    """One axisd run of --duration seconds; a flood (kind at rate; kind None: idle) in its middle."""
    duration_s = a.flood_s + 6.0  # start-up, 0.3 s idle, the flood, the marker, and slack for a slow VM
    g = None
    if kind is not None and rate is not None:
        # Started first, it floods on a line on its stdin: a Python start-up in the VM takes a second or more.
        ident, data = flood_frame(kind)
        g = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--paced-send", a.iface, f"{ident:x}",
                              data.hex(), str(rate), f"{a.flood_s:g}"], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if g.stdout.readline().strip() != "ready":
            raise RuntimeError(f"the flood sender did not start: {g.stderr.read().strip()}")
    bus = open_bus(a.iface, [can_id(NODE, STATUS)])
    tx0, drops0 = read_counter(a.iface, "tx_packets"), backlog_drops()
    d = Axisd(a.axisd, a.iface, tmpdir, ["--duration", f"{duration_s:g}", "--setpoint-timeout", "0"])
    sent_s = 0.0
    try:
        d.wait_up(bus)
        time.sleep(0.3)
        if kind is not None:
            t0 = time.monotonic()
            if g is not None:
                g.stdin.write("go\n")
                g.stdin.flush()
            else:  # as fast as possible: cangen, polling (not exiting) on ENOBUFS
                ident, data = flood_frame(kind)
                cmd = ["cangen", a.iface, "-I", f"{ident:03X}", "-L", str(len(data)), "-g", "0", "-p", "10"]
                if data:
                    cmd += ["-D", data.hex().upper()]
                g = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                time.sleep(a.flood_s)
                g.send_signal(signal.SIGTERM)
            g.wait(a.flood_s * 10 + 30)
            sent_s = a.flood_s if rate is not None else time.monotonic() - t0  # the paced sender runs flood_s
            err = g.stderr.read().strip()
            if g.returncode not in (0, -signal.SIGTERM) or err:
                print(f"can_bench: flood sender exited with {g.returncode}: {err}", file=sys.stderr)
        # One more frame: the kernel reports the receive-queue drop count (SO_RXQ_OVFL) with the next frame read.
        time.sleep(0.1)
        bus.send(can.Message(arbitration_id=can_id(NODE, HOST_HEARTBEAT), data=b"", is_extended_id=False))
        overrun = d.proc.poll() is not None  # axisd's --duration ended before the flood did: figures incomplete
    finally:
        bus.shutdown()
        # --duration ends it; SIGTERM only if it outlives its schedule by far (a hang).
        try:
            d.proc.wait(duration_s * 10 + 30)
        except subprocess.TimeoutExpired:
            pass
        s = d.stop()
    tx = read_counter(a.iface, "tx_packets") - tx0
    sent = tx - s["bus_tx_frames"] - 1  # everything on the interface minus axisd's own frames and the marker
    expected_ticks = int(round(duration_s * 1000))
    r = {
        "kind": kind or "idle",
        "overrun": overrun,
        "offered_fps": rate if kind is not None else 0,
        "sent": sent,
        "sent_fps": round(sent / sent_s) if sent_s > 0 else 0,
        "frames_handled": s["frames_handled"] - 1,
        "lost": sent + 1 - s["frames_handled"],
        "bus_rx_dropped": s["bus_rx_dropped"],
        "backlog_drops": backlog_drops() - drops0,
        "tx_dropped": s["tx_dropped"],
        "bus_tx_frames": s["bus_tx_frames"],
        "ticks": s["ticks"],
        "expected_ticks": expected_ticks,
        "late_ticks": s["late_ticks"],
        "resyncs": s["resyncs"],
        "mean_lateness_us": s["mean_lateness_us"],
        "max_lateness_us": s["max_lateness_us"],
    }
    return r


def verdict(r, idle):
    """ok: no frame lost, and no more resyncs, missing ticks and late ticks than the worst idle run (idle: a dict of
    those maxima). strict_ok: no frame lost, no resync, no missing tick, no late tick beyond the idle maximum: the
    same test where the idle runs are clean (a quiet host)."""
    missing = r["expected_ticks"] - r["ticks"]
    r["missing_ticks"] = missing
    why = []
    if r["overrun"]:
        why.append("axisd's --duration ended before the flood (a VM too slow for the timeline): not measured")
    if r["lost"] or r["bus_rx_dropped"] or r["backlog_drops"]:
        why.append(f"frames lost ({r['lost']}; rx queue {r['bus_rx_dropped']}, backlog {r['backlog_drops']})")
    if r["resyncs"] > idle["resyncs"]:
        why.append(f"{r['resyncs']} resyncs > {idle['resyncs']} idle")
    if missing > idle["missing_ticks"]:
        why.append(f"{missing} ticks missing > {idle['missing_ticks']} idle")
    if r["late_ticks"] > idle["late_ticks"]:
        why.append(f"{r['late_ticks']} late ticks > {idle['late_ticks']} idle")
    r["ok"] = not why
    r["why"] = "; ".join(why)
    r["strict_ok"] = r["ok"] and r["resyncs"] == 0 and missing == 0
    return r


def bench_throughput(a, tmpdir, log):
    """Idle runs before and after the loaded ones (the host's own load drifts), then the verdicts."""
    def idle_run(i):
        r = run_load(a, tmpdir, None, 0)
        r["missing_ticks"] = r["expected_ticks"] - r["ticks"]
        log(f"  idle {i}: late ticks {r['late_ticks']}, resyncs {r['resyncs']}, missing ticks {r['missing_ticks']}, "
            f"max lateness {r['max_lateness_us']:.0f} us")
        return r

    n_before = (a.baseline_runs + 1) // 2
    baseline = [idle_run(i + 1) for i in range(n_before)]
    runs = []
    for kind in a.kinds:
        for rate in a.rates:
            runs.append(run_load(a, tmpdir, kind, rate))
            r = runs[-1]
            log(f"  {kind:9} offered {rate or 'max'!s:>6}/s: sent {r['sent_fps']:>6}/s, "
                f"handled {r['frames_handled']:>7},"
                f" lost {r['lost']:>6}, late ticks {r['late_ticks']:>4}, resyncs {r['resyncs']:>4}, "
                f"missing ticks {r['expected_ticks'] - r['ticks']:>4}")
    baseline += [idle_run(n_before + i + 1) for i in range(a.baseline_runs - n_before)]
    idle = {k: max(b[k] for b in baseline) for k in ("late_ticks", "resyncs", "missing_ticks")}
    for r in runs:
        verdict(r, idle)
        log(f"  {r['kind']:9} {r['sent_fps']:>6}/s: {'ok' if r['ok'] else 'NOT ok: ' + r['why']}"
            f"{' (strict)' if r['strict_ok'] else ''}")
    best, best_strict, best_no_loss = {}, {}, {}
    for kind in a.kinds:
        best_no_loss[kind] = max([r["sent_fps"] for r in runs if r["kind"] == kind and not r["overrun"] and not (
            r["lost"] or r["bus_rx_dropped"] or r["backlog_drops"])], default=0)
        best[kind] = max([r["sent_fps"] for r in runs if r["kind"] == kind and r["ok"]], default=0)
        best_strict[kind] = max([r["sent_fps"] for r in runs if r["kind"] == kind and r["strict_ok"]], default=0)
    return {"idle_max": idle, "baseline": baseline, "runs": runs, "max_ok_fps": best, "max_strict_ok_fps": best_strict,
            "max_no_loss_fps": best_no_loss}


def parse_rates(text):
    out = []
    for t in text.split(","):
        t = t.strip().lower()
        out.append(None if t == "max" else int(float(t.rstrip("k")) * (1000 if t.endswith("k") else 1)))
    return out


def main():
    if len(sys.argv) == 7 and sys.argv[1] == "--paced-send":  # the flood sender, a child process of run_load
        iface, ident, data, rate, seconds = sys.argv[2:]
        print("ready", flush=True)
        sys.stdin.readline()
        print(paced_send(iface, int(ident, 16), bytes.fromhex(data), float(rate), float(seconds)))
        return
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                epilog="See docs/performance.md (CAN: setpoint latency and frame throughput).")
    p.add_argument("--iface", default="vcan0", help="CAN interface [vcan0]")
    p.add_argument("--axisd", default="build/host/bin/axisd", help="axisd binary [build/host/bin/axisd]")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    p.add_argument("--moves", type=int, default=500, help="MOVE frames for the latency [500]")
    p.add_argument("--rates", default="1k,2k,5k,10k,20k,50k,max",
                   help="offered frame rates, frames/s, 'max' for cangen -g 0 [1k,2k,5k,10k,20k,50k,max]")
    p.add_argument("--kinds", default="heartbeat,get_param", help="flood frames: heartbeat, get_param or both")
    p.add_argument("--flood-s", type=float, default=2.0, help="seconds per flood [2]")
    p.add_argument("--baseline-runs", type=int, default=2, help="idle runs for the late-tick baseline [2]")
    p.add_argument("--seed", type=int, default=1, help="random seed of the MOVE phases [1]")
    p.add_argument("--no-latency", action="store_true", help="skip the latency part")
    p.add_argument("--no-throughput", action="store_true", help="skip the throughput part")
    a = p.parse_args()
    a.rates = parse_rates(a.rates)
    a.kinds = [k.strip() for k in a.kinds.split(",") if k.strip()]
    if any(k not in ("heartbeat", "get_param") for k in a.kinds):
        p.error("--kinds: heartbeat and/or get_param")
    if not os.access(a.axisd, os.X_OK):
        sys.exit(f"can_bench: {a.axisd} not found: cmake --build --preset host --target axisd")
    if not os.path.isdir(f"/sys/class/net/{a.iface}"):
        sys.exit(f"can_bench: no interface {a.iface} (a kernel without CAN: run it in tools/vcan-vm)")

    log = (lambda s: print(s, file=sys.stderr, flush=True)) if a.json else (lambda s: print(s, flush=True))
    result = {
        "host": {"kernel": platform.release(), "cpus": os.cpu_count(),
                 "in_vcan_vm": os.environ.get("VCANVM_GUEST") == "1"},
        "iface": a.iface,
    }
    with tempfile.TemporaryDirectory(prefix="can_bench.") as tmpdir:
        if not a.no_latency:
            log(f"== setpoint-to-first-tick latency ({a.moves} MOVE frames at random phases)")
            L = bench_latency(a, tmpdir)
            result["latency"] = L
            h = L["host_move_to_ack"]
            log(f"  axisd (frame rx timestamp -> start of the tick using it), {L['moves_measured']} moves: median "
                f"{L['median_us']:.0f} us ({L['median_ticks']:.2f} ticks), p99 {L['p99_us']:.0f} us "
                f"({L['p99_ticks']:.2f} ticks), max {L['max_us']:.0f} us ({L['max_ticks']:.2f} ticks)")
            log(f"  host (MOVE -> ACK, kernel timestamps), {h['n']} moves: median {h['median_us']:.0f} us, p99 "
                f"{h['p99_us']:.0f} us, max {h['max_us']:.0f} us; late ticks {L['late_ticks']}/{L['ticks']}, "
                f"resyncs {L['resyncs']}")
        if not a.no_throughput:
            log(f"== frames/s accepted without dropping a tick ({a.flood_s:g} s floods of node {NODE})")
            result["throughput"] = bench_throughput(a, tmpdir, log)
            for k, v in result["throughput"]["max_ok_fps"].items():
                log(f"  largest rate accepted without dropping a tick, {k}: {v} frames/s (strict: "
                    f"{result['throughput']['max_strict_ok_fps'][k]} frames/s; without losing a frame, ticks aside: "
                    f"{result['throughput']['max_no_loss_fps'][k]} frames/s)")
    if a.json:
        print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
