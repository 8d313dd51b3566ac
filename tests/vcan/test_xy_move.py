"""Two axisd on one vcan0 (X on node 1, Y on node 2, lock-step) execute a coordinated XY move sent by axisctl: both
reach their targets, and the path stays near the straight line (axisctl scales each axis's limits so that the two
trapezoids are copies of one another)."""
import os
import subprocess
import sys
import threading

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

X_M, Y_M = 0.004, 0.002  # 4000 and 2000 counts
axisctl = os.path.join(BIN, "axisctl")


def run(*args):
    cmd = [axisctl, "--iface", IFACE, "--lockstep", "--timeout", "10", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    print(f"$ {' '.join(cmd[1:])}\n{r.stdout}{r.stderr}", end="")
    if r.returncode != 0:
        fail(f"axisctl {' '.join(args)} exited with {r.returncode}")
    return r.stdout


x, y = Axisd(node=1, lockstep=True), Axisd(node=2, lockstep=True)
samples = {1: [], 2: []}  # per node: (tick, position) from each MOTION + STATUS pair
stop = threading.Event()


def listen():
    with bus() as lb:
        pending = {}
        while True:
            m = lb.recv(timeout=0.5)
            if m is None and stop.is_set():
                break  # stopped and the socket's queue drained
            d = decode(m) if m is not None else None
            if d is None or d[0] not in samples:
                continue
            if d[1] == "status":
                pending[d[0]] = d[2]["position"]
            elif d[1] == "motion" and d[0] in pending:
                samples[d[0]].append((d[2]["tick"], pending.pop(d[0])))


try:
    with bus() as b:
        x.wait_ready(b)
        y.wait_ready(b)
    t = threading.Thread(target=listen)
    t.start()
    run("--node", "1", "enable")
    run("--node", "2", "enable")
    run("xy-move", str(X_M), str(Y_M), "--x-node", "1", "--y-node", "2", "--wait", "--wait-timeout", "120")
    stop.set()
    t.join()
finally:
    stop.set()
    sx, sy = x.stop(), y.stop()

# Pair the two axes' samples by tick.
ys = dict(samples[2])
path = [(px, ys[tick]) for tick, px in samples[1] if tick in ys]
if len(path) < 10:
    fail(f"only {len(path)} paired samples of the two axes")
fx, fy = path[-1]
print(f"final position: X {fx} counts, Y {fy} counts; {len(path)} samples; X {sx['ticks']} ticks, Y {sy['ticks']}")
if abs(fx - 4000) > 1 or abs(fy - 2000) > 1:
    fail(f"final position ({fx}, {fy}) is not within one count of (4000, 2000)")
# Distance from the line through (0, 0) and (4000, 2000), in counts.
worst = max(abs(2000 * px - 4000 * py) / (4000**2 + 2000**2) ** 0.5 for px, py in path)
print(f"largest distance from the straight line: {worst:.1f} counts")
if worst > 50:
    fail(f"the path left the straight line by {worst:.1f} counts (> 50)")
if sx["ticks"] != sy["ticks"]:
    fail(f"the two axes ran {sx['ticks']} and {sy['ticks']} ticks: lock-step lost a SYNC")
print("ok: XY move by axisctl")
