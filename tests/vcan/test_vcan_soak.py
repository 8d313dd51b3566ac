"""The soak over CAN, short (tools/lib/vcan_soak.py; `tools/soak --vcan` runs the long one): the XY stage (two
axisd in lock-step, each the CiA 402 master of a sim-drive on vcan1/vcan2) for 6 simulated seconds with moves,
parameter writes, garbage and a fault every 2 s per axis on average: no missed tick, no lost frame, every command
answered as expected, no invariant violated in any tick."""
import os
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
script = os.path.join(here, "..", "..", "tools", "lib", "vcan_soak.py")
r = subprocess.run([sys.executable, script, "--minutes", "0.1", "--faults-per-minute", "30", "--seed", "3"],
                   timeout=540)
sys.exit(r.returncode)
