"""axisctl track over CAN in lock-step against axis-sim track in process (issue 14; docs/tracking.md "Over CAN").

Two axisd --lockstep --stage-axis x|y (the XY stage's axes with exactly the plant and parameters axis-sim track gives
them) on vcan0, axisctl track drives the same circle as axis-sim track --can-velocity-shift K (the setpoints as
STREAM_POINT carries them). Checked: both streams start on the same tick, and the positions agree within one count on
every tick (the CAN side's STATUS reports the count read at the start of tick j, axis-sim records the true position
before tick j: no delay between them, the difference is the encoder's quantization). Printed, not checked: the
difference to axis-sim track's default floats with accelerations, and the bus load of the stream at 1000, 200 and
100 Hz from the frames candump captured (stuffed bits computed on each frame's own bits). Then a refused point:
axisctl track exits 2 with the reason when a soft limit refuses the path."""
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

axisctl = os.path.join(BIN, "axisctl")
axis_sim = os.path.join(BIN, "axis-sim")
tmp = tempfile.mkdtemp(prefix="track_can_")
PATH = ["--radius", "2", "--feed", "2000"]
START = 10  # --start-after (axisctl) = --start-tick (axis-sim track)


def run(cmd, expect=0):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    print(f"$ {' '.join(os.path.basename(c) if i == 0 else c for i, c in enumerate(cmd))}\n{r.stdout[-3000:]}"
          f"{r.stderr[-2000:]}", end="")
    if expect is not None and r.returncode != expect:
        fail(f"{os.path.basename(cmd[0])} exited with {r.returncode}, expected {expect}")
    return r


def track(*args, expect=0):
    return run([axisctl, "--iface", IFACE, "--lockstep", "--timeout", "10", "track", *args], expect)


def per_tick(file, key):
    """axisctl's CSV rows by relative tick j (the j-th tick after the releasing SYNC)."""
    out = {}
    for r in csv.DictReader(open(file)):
        out[round(float(r["t_s"]) * 1000) + START] = r
    return out


def max_difference(can_rows, sim_file, count_m):
    sim = list(csv.DictReader(open(sim_file)))
    worst = {"x": (0.0, 0), "y": (0.0, 0)}
    n = 0
    for j, r in can_rows.items():
        i = j - 1  # axis-sim's row i is tick i + 1, recorded before it
        if i < 0 or i >= len(sim):
            continue
        n += 1
        for a in "xy":
            d = (int(r[f"{a}_counts"]) - int(r_origin[a])) - float(sim[i][f"{a}_m"]) / count_m
            if abs(d) > abs(worst[a][0]):
                worst[a] = (d, j)
    return worst, n


# --- bus load: the stuffed length of each captured frame -------------------------------------------------------
def crc15(bits):
    crc = 0
    for b in bits:
        nxt = b ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if nxt:
            crc ^= 0x4599
    return crc


def frame_bits(can_id, data):
    """Bits on the wire of a classic base-format data frame, with its actual stuff bits, plus the 3-bit IFS."""
    bits = [0]  # SOF
    bits += [(can_id >> (10 - i)) & 1 for i in range(11)]
    bits += [0, 0, 0]  # RTR, IDE, r0
    bits += [(len(data) >> (3 - i)) & 1 for i in range(4)]
    for byte in data:
        bits += [(byte >> (7 - i)) & 1 for i in range(8)]
    crc = crc15(bits)
    bits += [(crc >> (14 - i)) & 1 for i in range(15)]
    stuffed, run_bit, run_len = 0, None, 0
    for b in bits:  # SOF through CRC are stuffed; a stuff bit counts in the next run
        if b == run_bit:
            run_len += 1
        else:
            run_bit, run_len = b, 1
        if run_len == 5:
            stuffed += 1
            run_bit, run_len = 1 - b, 1
    return len(bits) + stuffed + 1 + 2 + 7 + 3  # CRC delimiter, ACK slot + delimiter, EOF, IFS


def capture(rate_hz):
    """axisctl track at one stream rate with candump on vcan0; returns (frames, report)."""
    log = os.path.join(tmp, f"candump_{rate_hz}.log")
    dump = subprocess.Popen(["candump", "-L", IFACE], stdout=open(log, "w"), stderr=subprocess.DEVNULL)
    try:
        time.sleep(0.3)
        r = track(*PATH, "--stream-rate", str(rate_hz))
        time.sleep(0.3)
    finally:
        dump.terminate()
        dump.wait()
    frames = []
    for line in open(log):
        parts = line.split()
        if len(parts) < 3 or "#" not in parts[2]:
            continue
        ident, payload = parts[2].split("#", 1)
        frames.append((int(ident, 16), bytes.fromhex(payload)))
    return frames, r.stdout


x, y = Axisd(node=1, lockstep=True, extra=["--stage-axis", "x"]), Axisd(node=2, lockstep=True, extra=["--stage-axis", "y"])
r_origin = {}
try:
    with bus() as b:
        x.wait_ready(b)
        y.wait_ready(b)

    # --- the same circle over CAN and in process -----------------------------------------------------------------
    can_csv = os.path.join(tmp, "can.csv")
    rep = json.loads(track(*PATH, "--csv", can_csv, "--json").stdout)
    shift = rep["velocity_shift"]
    r_origin = {"x": rep["origin_counts"]["x"], "y": rep["origin_counts"]["y"]}
    if not rep["same_start_tick"] or rep["first_stream_tick"]["x"] != rep["first_stream_tick"]["y"]:
        fail(f"the streams did not start on the same tick: {rep['first_stream_tick']} {rep['first_stream_motion_tick']}")
    if rep["first_stream_tick"]["x"] != START:
        fail(f"the streams started {rep['first_stream_tick']['x']} ticks after the SYNC, not {START}")
    print(f"both streams started on MOTION tick {rep['first_stream_motion_tick']['x']}, {START} ticks after the "
          f"releasing SYNC; velocity unit 2^{shift} counts/s")
    sim_csv = os.path.join(tmp, "sim.csv")
    run([axis_sim, "track", *PATH, "--can-velocity-shift", str(shift), "--start-tick", str(START), "--csv", sim_csv])
    float_csv = os.path.join(tmp, "sim_float.csv")
    run([axis_sim, "track", *PATH, "--start-tick", str(START), "--csv", float_csv])
    rows = per_tick(can_csv, "x")
    worst, n = max_difference(rows, sim_csv, rep["count_m"])
    wf, _ = max_difference(rows, float_csv, rep["count_m"])
    print(f"per-tick difference CAN - in process (same setpoints), {n} ticks: max x {worst['x'][0]:+.3f} counts "
          f"(tick {worst['x'][1]}), y {worst['y'][0]:+.3f} (tick {worst['y'][1]})")
    print(f"per-tick difference CAN - in process (float velocity and acceleration): max x {wf['x'][0]:+.3f}, "
          f"y {wf['y'][0]:+.3f} counts")
    if n < 500:
        fail(f"only {n} ticks compared")
    if max(abs(worst["x"][0]), abs(worst["y"][0])) > 1.0:
        fail("the CAN circle differs from the in-process one by more than one count")

    # --- bus load per axis -----------------------------------------------------------------------------------------
    print("bus load of the stream, measured (lock-step: time is the ticks; STATUS+MOTION+STREAM_STATUS go out after "
          "every SYNC here, which a real-time node sends at its status rate instead)")
    print("rate_hz | STREAM_POINT frames (x) | ticks from the first to the last | measured points/s | stuffed bits "
          "mean, max | load per axis at 1 Mbit/s | at 500 kbit/s")
    kinds = {}
    for rate in (1000, 200, 100):
        frames, out = capture(rate)
        at = [k for k, (i, d) in enumerate(frames) if (i >> 5) == 1 and (i & 0x1F) in (0x09, 0x0A)]
        if not at:
            fail(f"no STREAM_POINT frames of node 1 captured at {rate} Hz")
        # One SYNC per tick in lock-step: the stream's span in ticks is the SYNCs between its first and last point.
        span = sum(1 for i, d in frames[at[0]:at[-1] + 1] if i == 0x001) + 1
        bits = [frame_bits(*frames[k]) for k in at]
        per_s = len(at) / (span / 1000.0)  # the points are sent lead periods ahead: a little above the rate
        load = sum(bits) / len(bits) * rate  # bits per second at the stream's rate, from the captured lengths
        print(f"{rate} | {len(at)} | {span} | {per_s:.1f} | {sum(bits) / len(bits):.1f}, {max(bits)} | "
              f"{100 * load / 1e6:.2f} % | {100 * load / 5e5:.2f} %")
        for i, d in frames:
            kinds.setdefault((i & 0x1F) if i != 0x001 else -1, []).append(frame_bits(i, d))
    names = {-1: "SYNC", 0x08: "STREAM_BEGIN", 0x09: "STREAM_POINT", 0x0A: "STREAM_LAST", 0x10: "STATUS",
             0x11: "MOTION", 0x17: "STREAM_STATUS", 0x15: "ACK", 0x06: "GET_PARAM", 0x12: "PARAM_VALUE"}
    print("stuffed bits per frame kind (all captures): " + ", ".join(
        f"{names.get(k, hex(k))} {sum(v) / len(v):.1f} (max {max(v)}, {len(v)} frames)" for k, v in sorted(kinds.items())))
finally:
    sx, sy = x.stop(), y.stop()

# --- a refused point: axisctl track stops with the reason and exit 2 ------------------------------------------------
x, y = Axisd(node=1, lockstep=True, extra=["--stage-axis", "x"]), Axisd(node=2, lockstep=True, extra=["--stage-axis", "y"])
try:
    with bus() as b:
        x.wait_ready(b)
        y.wait_ready(b)
    run([axisctl, "--iface", IFACE, "--lockstep", "--node", "1", "set", "soft_limit_min_counts", "-1000"])
    r = track(*PATH, expect=2)
    if "outside_soft_limits" not in r.stderr or "refused a STREAM_POINT" not in r.stderr:
        fail("axisctl track did not say which point was refused and why")
finally:
    x.stop()
    y.stop()
print("ok: axisctl track over CAN = axis-sim track within one count per tick")
