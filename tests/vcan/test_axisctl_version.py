"""axisctl refuses a node that speaks another protocol version (docs/protocol.md, exit status 6): a stand-in node on
vcan0 answers GET_PARAM protocol_version with 1, then with 3; axisctl must exit 6 with the documented message before
it sends the command it was asked for. The same stand-in answering 2 (this build's version) lets the command through.
"""
import os
import re
import struct
import subprocess
import sys
import threading

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

NODE = 7
axisctl = os.path.join(BIN, "axisctl")


def stand_in(version, seen, stop, ready):
    """Node NODE as far as axisctl sees it: PARAM_VALUE for protocol_version, ACK for anything else; records every
    command frame it gets. `ready` is set once its socket is open (a frame sent before that would be missed)."""
    b = bus()
    ready.set()
    while not stop.is_set():
        m = b.recv(timeout=0.05)
        if m is None or m.is_extended_id or m.arbitration_id >> 5 != NODE:
            continue
        cmd = m.arbitration_id & 0x1F
        if cmd >= 0x10:
            continue
        seen.append((cmd, bytes(m.data)))
        if cmd == GET_PARAM and len(m.data) >= 1 and m.data[0] == PARAM["protocol_version"]:
            b.send(msg(NODE, PARAM_VALUE, struct.pack("<B3xi", PARAM["protocol_version"], version)))
        else:
            b.send(msg(NODE, ACK, [cmd]))
    b.shutdown()


def run_against(version):
    seen, stop, ready = [], threading.Event(), threading.Event()
    t = threading.Thread(target=stand_in, args=(version, seen, stop, ready))
    t.start()
    if not ready.wait(timeout=30):
        fail("the stand-in node did not open its socket")
    try:
        r = subprocess.run([axisctl, "--iface", IFACE, "--node", str(NODE), "--timeout", "2", "enable"],
                           capture_output=True, text=True, timeout=60)
    finally:
        stop.set()
        t.join()
    print(f"version {version}: exit {r.returncode}, stdout {r.stdout.strip()!r}, stderr {r.stderr.strip()!r}")
    return r, seen


ours = None
for other in (0, 1, 99):
    r, seen = run_against(other)
    if r.returncode != 6:
        fail(f"axisctl against protocol version {other} exited {r.returncode}, not 6")
    m = re.search(rf"node {NODE} speaks protocol version {other}, axisctl speaks (\d+)", r.stderr)
    if m is None:
        fail(f"axisctl's message does not name both versions: {r.stderr!r}")
    ours = int(m.group(1))
    if any(cmd == ENABLE for cmd, _ in seen):
        fail("axisctl sent ENABLE to a node of another protocol version")
r, seen = run_against(ours)
if r.returncode != 0 or not any(cmd == ENABLE for cmd, _ in seen):
    fail(f"axisctl against its own version {ours} did not send ENABLE (exit {r.returncode})")
print(f"PASS: axisctl refuses protocol versions 0, 1 and 99 with exit 6 and sends to version {ours}")
