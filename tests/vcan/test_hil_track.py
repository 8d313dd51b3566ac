"""tools/hil --track (issue 14; docs/tracking.md "Over CAN"): the circle over CAN in lock-step with the XY stage in
the loop (two sim-drive --stage-axis x|y on vcan1/vcan2, two axisd --drive cia402 --stage-axis x|y on vcan0),
streamed by axisctl --lockstep track. Checked: both axes start on the same tick, and the positions agree within one
count on every tick with axis-sim track in process with the CiA 402 path modelled (--drive-delay-ticks 1: the
drive's tick of transport delay; --drive-rated-torque-mN 10000: the torque in per mille of sim-drive's rated
torque). Printed: the circular test's report and the difference to the in-process runs without the rounding and
without the delay."""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import fail  # noqa: E402

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
out = tempfile.mkdtemp(prefix="hil_track_")
r = subprocess.run([sys.executable, os.path.join(root, "tools", "lib", "hil_run.py"), "--track", "--out", out,
                    "--no-plot"], capture_output=True, text=True, timeout=300)
print(r.stdout[-4000:], r.stderr[-3000:], sep="")
if r.returncode != 0:
    fail(f"hil_run.py --track exited with {r.returncode}")
s = json.load(open(os.path.join(out, "hil_track.json")))
rep = s["axisctl"]
if not rep["same_start_tick"] or rep["first_stream_tick"]["x"] != rep["first_stream_tick"]["y"]:
    fail(f"the streams did not start on the same tick: {rep['first_stream_tick']}")
m = s["in_process"]["model"]
if m["ticks_compared"] < 500:
    fail(f"only {m['ticks_compared']} ticks compared")
if max(abs(v) for v in m["max_difference_counts"].values()) > 1.0:
    fail(f"the hil circle differs from axis-sim track ({m['options']}) by more than one count: {m}")
for f in ("hil_track.csv", "hil_track_can.csv"):
    if not os.path.exists(os.path.join(out, f)):
        fail(f"{f} not written")
print(f"ok: tools/hil --track = axis-sim track {m['options']} within one count per tick "
      f"(max {m['max_difference_counts']}), both axes started on tick {rep['first_stream_tick']['x']}")
