"""axisctl track in real time (issue 14; docs/tracking.md "axisctl track"): two real-time axisd --stage-axis x|y on
vcan0, a 2 mm circle at 2000 mm/min streamed at 200 and 100 Hz, paced by the nodes' own ticks. Checked: exit 0 (no
refused point, no fault, no underrun: axisctl exits 2 or 5 otherwise), every point accepted, samples over the whole
path. Printed, not checked (a VM's real-time loop): the circularity and the start tick of each axis."""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

axisctl = os.path.join(BIN, "axisctl")
x, y = Axisd(node=1, extra=["--stage-axis", "x"]), Axisd(node=2, extra=["--stage-axis", "y"])
try:
    with bus() as b:
        x.wait_ready(b)
        y.wait_ready(b)
    for rate in (200, 100):  # 1 kHz ran too (docs/tracking.md), with less margin for a loaded VM
        r = subprocess.run([axisctl, "--iface", IFACE, "--timeout", "10", "track", "--radius", "2", "--feed", "2000",
                            "--stream-rate", str(rate), "--json"], capture_output=True, text=True, timeout=300)
        print(r.stderr[-2000:], end="")
        if r.returncode != 0:
            fail(f"axisctl track in real time at {rate} Hz exited with {r.returncode}")
        rep = json.loads(r.stdout)
        sx, sy = rep["stream"]["x"], rep["stream"]["y"]
        if sx["accepted"] != sy["accepted"] or sx["accepted"] < 60:
            fail(f"points accepted x {sx['accepted']}, y {sy['accepted']}")
        if rep["samples"] < 60:
            fail(f"only {rep['samples']} samples")
        print(f"{rate} Hz: {sx['accepted']} points per axis, {rep['samples']} samples, circularity "
              f"{rep['circularity_m'] / rep['count_m']:.1f} counts, first STATUS with the stream "
              f"{rep['first_stream_tick']['x']} / {rep['first_stream_tick']['y']} ticks after the SYNC (x / y)")
finally:
    x.stop()
    y.stop()
print("ok: axisctl track in real time")
