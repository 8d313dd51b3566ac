"""The loop closed over CAN through a CiA 402 drive (docs/cia402.md), in lock-step:
1. the same scenario run with the plant in process and one tick of transport delay (axisd --drive sim
   --drive-delay-ticks 1, with the drive's torque unit) and over vcan1 through sim-drive (axisd --drive cia402) gives
   the same trajectory, tick for tick, within one encoder count;
2. the axis enables where the drive reports it: sim-drive boots 10 mm from zero and ENABLE arrives before the first
   TPDO; the axis holds 10 mm, it does not drive toward count 0;
3. the drive bus carries per tick exactly the frames the bus-load arithmetic counts (SYNC, RPDO1, TPDO1)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

COMMON = ("--status-rate", "0", "--setpoint-timeout", "0", "--compensator", "proposed-sampled")
MOVES = [(1000, 700), (-500, 700), (20000, 900), (19900, 600)]  # (target counts, ticks to record)


def enable(st, node=1, limit=200):
    request(st.b, msg(node, ENABLE), node=node)
    for i in range(limit):
        out = st.step(1)
        if out["status"]["state"] == 1:
            return i + 1
    fail(f"the axis did not enable within {limit} ticks: {out}")


def scenario(extra, drive_extra=None):
    """Runs MOVES on a lock-step axisd; returns per move the positions of every tick after the MOVE."""
    drive = SimDrive(extra=drive_extra) if drive_extra is not None else None
    axisd = Axisd(node=1, lockstep=True, extra=COMMON + tuple(extra))
    traj = []
    try:
        with bus() as b:
            axisd.wait_ready(b)
            st = Stepper(b)
            st.step(1)
            ticks = enable(st)
            print(f"  enabled after {ticks} ticks")
            for target, n in MOVES:
                r = request(b, move(1, target), node=1)
                if r[1] != "ack":
                    fail(f"MOVE {target} refused: {r}")
                pos = []
                for _ in range(n):
                    pos.append(st.step(1)["status"]["position"])
                traj.append(pos)
    finally:
        axisd.stop()
        if drive is not None:
            drive.stop()
    return traj


print("in process, one tick of delay:")
# The in-process model of the CAN path: one tick of delay and the drive's torque unit (per mille of sim-drive's
# 10 N rated torque: 0.01 N). Without the unit the runs part at an encoder edge and differ by up to 33 counts during
# the transient (the loop is sensitive to 0.005 N there); the end positions agree either way.
a = scenario(("--drive", "sim", "--drive-delay-ticks", "1", "--drive-rated-torque-mN", "10000"))
print("over vcan1 through sim-drive:")
b = scenario(("--drive", "cia402", "--drive-iface", DRIVE_IFACE), drive_extra=())
worst = 0
for i, ((target, n), pa, pb) in enumerate(zip(MOVES, a, b)):
    d = max(abs(x - y) for x, y in zip(pa, pb))
    worst = max(worst, d)
    print(f"move {i} to {target}: end {pa[-1]} / {pb[-1]} counts, largest difference {d} counts over {n} ticks")
    if abs(pa[-1] - target) > 5:
        fail(f"move {i}: the in-process run ended at {pa[-1]}, not near {target}")
if worst > 1:
    fail(f"the trajectories differ by {worst} counts (> 1)")
print(f"ok: same trajectory tick for tick (largest difference {worst} count)")

# 2. Enabling 10 mm from zero, ENABLE before the first TPDO (no SYNC has been sent yet).
drive = SimDrive(extra=("--initial-position-m", "0.01"))
axisd = Axisd(node=1, lockstep=True, extra=COMMON + ("--drive", "cia402", "--drive-iface", DRIVE_IFACE))
try:
    with bus() as bb:
        axisd.wait_ready(bb)
        r = request(bb, msg(1, ENABLE), node=1)
        if r[1] != "ack":
            fail(f"ENABLE before the first tick: {r}")
        st = Stepper(bb)
        worst_uc, positions, states = 0.0, [], []
        for _ in range(300):
            out = st.step(1)
            positions.append(out["status"]["position"])
            states.append(out["status"]["state"])
            worst_uc = max(worst_uc, abs(out["motion"]["u_c"]))
        print(f"enable at 10 mm: first states {states[:8]}, positions {min(positions)}..{max(positions)} counts, "
              f"largest |u_c| {worst_uc:.2f} N")
        if states[-1] != 1:
            fail(f"the axis is not enabled after 300 ticks (state {STATES[states[-1]]})")
        if min(positions) < 9_995 or max(positions) > 10_005:
            fail(f"the axis left 10 mm: {min(positions)}..{max(positions)} counts")
        if worst_uc > 20.0:
            fail(f"|u_c| reached {worst_uc:.1f} N while holding (a run toward count 0 saturates at 100 N)")
finally:
    axisd.stop()
    drive.stop()
print("ok: enabled where the drive is (10 mm), ENABLE before the first TPDO")

# 3. Frames per tick on the drive bus, counted by a listener on vcan1 in lock-step (exact: one cycle per SYNC).
drive = SimDrive()
axisd = Axisd(node=1, lockstep=True, extra=COMMON + ("--drive", "cia402", "--drive-iface", DRIVE_IFACE))
try:
    with bus() as hb, can.Bus(interface="socketcan", channel=DRIVE_IFACE) as db:
        axisd.wait_ready(hb)
        st = Stepper(hb)
        st.step(1)
        enable(st)
        time.sleep(0.2)
        while db.recv(timeout=0) is not None:  # the drive's heartbeat keeps coming (every 100 ms): no waiting here
            pass
        n = 200
        counts = {}

        def count():  # after each burst: the socket's queue holds about 270 frames, fewer than 200 ticks make
            m = db.recv(timeout=0)
            while m is not None:
                if not m.is_error_frame:
                    counts[(m.arbitration_id, len(m.data))] = counts.get((m.arbitration_id, len(m.data)), 0) + 1
                m = db.recv(timeout=0)

        for _ in range(n // 10):
            st.step(10)  # lock-step: every frame of those ticks has been sent once the STATUS after them came
            time.sleep(0.02)
            count()
finally:
    axisd.stop()
    drive.stop()
print("drive bus frames over", n, "ticks:", {f"0x{k[0]:03X}/{k[1]}B": v for k, v in sorted(counts.items())})
for key, what in (((0x080, 0), "SYNC"), ((0x201, 4), "RPDO1"), ((0x181, 6), "TPDO1")):
    if counts.get(key, 0) != n:
        fail(f"{what} (0x{key[0]:03X}, {key[1]} bytes) seen {counts.get(key, 0)} times in {n} ticks, not {n}")
bits = sum((47 + 8 * k[1] + (34 + 8 * k[1] - 1) // 4) * v for k, v in counts.items()) / n * 1000
print(f"ok: one SYNC, RPDO1 and TPDO1 per tick: {bits / 1e3:.1f} kbit/s at 1 kHz with worst-case stuffing "
      f"({bits / 1e4:.1f} % of 1 Mbit/s)")
if bits > 0.5e6:
    fail(f"the drive bus would be {bits / 1e4:.1f} % loaded at 1 kHz (> 50 %)")
