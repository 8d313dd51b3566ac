"""Malformed frames, random frames and a flood at the bus's full rate against axisd in real time: every malformed
frame class gets its documented ERROR reply (docs/protocol.md), random frames change nothing, and through a flood
the axis keeps its state, its position and its 1 kHz tick (error replies capped per tick, the suppression flagged).
The VM runs on emulated CPUs: tick timing there has millisecond outliers, so the tick check is a rate, not a
deadline."""
import os
import random
import struct
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

ax = Axisd(node=1, extra=["--status-rate", "100"])
try:
    with bus() as b:
        ax.wait_ready(b)
        if request(b, msg(1, ENABLE))[1] != "ack":
            fail("ENABLE not acknowledged")
        if request(b, move(1, 1000))[1] != "ack":
            fail("MOVE not acknowledged")
        wait_for(b, lambda d: d[0] == 1 and d[1] == "status" and d[2]["flags"] & FLAG_AT_TARGET, 30, "at target")

        # 1. Each malformed class and its documented code (the ERROR frame names the command, too).
        nan = struct.pack("<B3xf", PARAM["kp"], float("nan"))
        cases = [
            ("ENABLE with DLC 1", msg(1, ENABLE, [0]), "wrong_length", ENABLE),
            ("MOVE with DLC 3", msg(1, MOVE, [1, 2, 3]), "wrong_length", MOVE),
            ("command 0x0C", msg(1, 0x0C), "unknown_command", 0x0C),
            ("GET_PARAM 200", msg(1, GET_PARAM, [200]), "unknown_parameter", GET_PARAM),
            ("SET kp = -1", set_param_f(1, PARAM["kp"], -1.0), "out_of_range", SET_PARAM),
            ("SET kp = NaN", msg(1, SET_PARAM, nan), "not_finite", SET_PARAM),
            ("SET kp = 1e8 (Eq. 7)", set_param_f(1, PARAM["kp"], 1e8), "rejected", SET_PARAM),
            ("SET protocol_version", set_param_i(1, PARAM["protocol_version"], 2), "read_only", SET_PARAM),
            ("MOVE outside soft limits", move(1, 5_000_000), "outside_soft_limits", MOVE),
            ("RTR ENABLE", can.Message(arbitration_id=0x021, is_remote_frame=True, dlc=0, is_extended_id=False),
             "remote_frame", ENABLE),
        ]
        for name, m, code, cmd in cases:
            r = request(b, m)
            if r[1] != "error" or r[2]["name"] != code or r[2]["command"] != cmd:
                fail(f"{name}: expected ERROR {code} for command 0x{cmd:02X}, got {r}")
            print(f"ok: {name} -> ERROR {code}")
        # Frames that are not this node's get no answer at all: extended ids, other nodes, a malformed SYNC.
        drain(b)
        for m in [can.Message(arbitration_id=0x021, data=b"", is_extended_id=True), msg(2, 0x0C),
                  can.Message(arbitration_id=0x001, data=b"\x00\x00", is_extended_id=False)]:
            b.send(m)
        b.send(msg(1, GET_PARAM, [PARAM["kp"]]))  # the next reply must be this one's
        r = wait_for(b, lambda d: d[0] == 1 and d[1] in ("ack", "error", "param"), what="GET kp")
        if r[1] != "param" or abs(r[2]["f"] - 28250.0) > 1e-3:
            fail(f"frames not addressed to node 1 were answered, or kp changed: {r}")

        # 2. Random frames: random ids over the whole 11-bit range, random lengths and bytes, minus the ones that
        # are valid commands of node 1 (those would be real, documented changes).
        rng = random.Random(4321)
        sent = 0
        while sent < 3000:
            ident, dlc = rng.randrange(0x800), rng.randrange(9)
            node, cmd = ident >> 5, ident & 0x1F
            if node == 1 and cmd in (ENABLE, DISABLE, CLEAR_FAULT, MOVE, SET_PARAM, HOST_HEARTBEAT):
                continue
            if node == 0 and cmd == 0x01:
                continue  # a SYNC: ignored in real time anyway
            b.send(can.Message(arbitration_id=ident, data=bytes(rng.randrange(256) for _ in range(dlc)),
                               is_extended_id=False))
            sent += 1
        time.sleep(0.5)
        drain(b)  # unread for the whole random phase: its queue may be full
        b.send(msg(1, GET_PARAM, [PARAM["kp"]]))
        wait_for(b, lambda d: d[0] == 1 and d[1] == "param" and d[2]["id"] == PARAM["kp"], what="GET kp after random")
        st = wait_for(b, lambda d: d[0] == 1 and d[1] == "status", what="STATUS after random frames")[2]
        if st["state"] != 1 or abs(st["position"] - 1000) > 2:
            fail(f"after {sent} random frames the axis is not enabled at 1000: {st}")
        print(f"ok: {sent} random frames, axis still enabled at {st['position']}")

    # 3. A flood of malformed frames (ENABLE with DLC 1) at full rate (cangen -g 0), while a second socket records
    # the node's STATUS/MOTION and ERROR frames: for a second before the flood (the baseline tick rate) until
    # shortly after it. Tick rates come from MOTION's tick field at the frames' kernel receive timestamps.
    statuses, errors, ticks, suppressed = [], 0, [], False
    with bus() as rec:
        rec.set_filters([{"can_id": 0x030, "can_mask": 0x7FC, "extended": False}])  # 0x030..0x033
        done = threading.Event()

        def record():
            global errors, suppressed
            while True:
                m = rec.recv(timeout=0.2)
                if done.is_set() and (m is None or time.monotonic() > give_up):
                    return  # drained (the status stream is off by now), or bounded in any case
                if m is None:
                    continue
                d = decode(m)
                if d and d[1] == "status":
                    statuses.append(d[2])
                    suppressed |= bool(d[2]["flags"] & FLAG_ERRORS_SUPPRESSED)
                elif d and d[1] == "motion":
                    ticks.append((m.timestamp, d[2]["tick"]))
                elif d and d[1] == "error" and d[2]["name"] == "wrong_length":
                    errors += 1

        give_up = float("inf")
        recorder = threading.Thread(target=record, daemon=True)
        recorder.start()
        t_base = time.time()
        time.sleep(1.0)
        t0 = time.monotonic()
        t0_wall = time.time()
        flood = subprocess.run(["cangen", IFACE, "-g", "0", "-I", "021", "-L", "1", "-D", "00", "-n", "20000"],
                               capture_output=True, text=True, timeout=300)
        elapsed = time.monotonic() - t0
        t1_wall = time.time()
        time.sleep(0.5)
        with bus() as b:  # end the status stream, so that the recorder can drain its queue and stop
            b.send(set_param_i(1, PARAM["status_rate_hz"], 0))
            wait_for(b, lambda d: d[0] == 1 and d[1] == "param" and d[2]["id"] == PARAM["status_rate_hz"], 30,
                     "PARAM_VALUE status_rate_hz")
        give_up = time.monotonic() + 60
        done.set()
        recorder.join(timeout=90)
        if flood.returncode != 0:
            print(f"note: cangen exited {flood.returncode}: {flood.stderr.strip()}")

    def tick_rate(start, end):
        """Ticks per second over [start, end] (wall clock), from the MOTION frames received in it."""
        inside = [(ts, tick) for ts, tick in ticks if start <= ts <= end]
        if len(inside) < 2:
            return 0.0, 0
        span = (inside[-1][1] - inside[0][1]) % 65536
        return span / max(inside[-1][0] - inside[0][0], 1e-3), span

    base_rate, _ = tick_rate(t_base, t0_wall)
    flood_rate, span = tick_rate(t0_wall, t1_wall)
    print(f"flood: 20000 frames in {elapsed:.2f} s ({20000 / elapsed:.0f} frames/s), {errors} ERROR replies, "
          f"{len(statuses)} STATUS frames; tick rate {base_rate:.0f}/s before, {flood_rate:.0f}/s during the flood "
          f"({span} ticks); suppression flagged: {suppressed}")
    if errors == 0:
        fail("no ERROR reply to the flood's malformed frames")
    if not suppressed:
        fail("the flood's error replies were never capped (flag errors_suppressed never set)")
    last = statuses[-1]
    if last["state"] != 1 or abs(last["position"] - 1000) > 2:
        fail(f"after the flood the axis is not enabled at 1000: {last}")
finally:
    stats = ax.stop()
print(f"axisd: {stats}")
if stats["frames_handled"] < 20000:
    print(f"note: axisd handled {stats['frames_handled']} frames; the rest were dropped by the kernel "
          f"(bus_rx_dropped {stats['bus_rx_dropped']})")
# The emulated VM's own tick rate depends on how busy its host is (docs/performance.md: idle runs miss up to 43 % of
# their ticks under load), so the flood is judged against the rate just before it. On a busy host the flood's
# in-kernel delivery alone (cangen and the vcan receive path in the same emulated VM) takes up to two thirds of the
# VM's CPU, whatever axisd does (it then handles only what its time bound allows and the kernel drops the rest), so
# the floor is a quarter: it catches a tick that the flood stops, not a real-time deadline. bench/can_bench.py
# measures the real-time figures.
if flood_rate < 0.25 * base_rate or flood_rate < 50:
    fail(f"the tick ran at {flood_rate:.0f}/s during the flood against {base_rate:.0f}/s just before it")
if stats["errors_sent"] > 4 * stats["ticks"]:
    fail(f"{stats['errors_sent']} error replies in {stats['ticks']} ticks: above the budget of 4 per tick")
if stats["state"] != "enabled":
    fail(f"axisd ended in state {stats['state']}")
print("ok: malformed, random and flood")
