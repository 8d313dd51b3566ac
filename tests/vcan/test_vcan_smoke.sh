#!/usr/bin/env bash
# Smoke test of the vcan test pipeline (ctest label vcan, on the host's vcan0 or inside tools/vcan-vm): the interface
# exists and is up, can-utils send and receive a frame on it, and Debian's python-can exchanges a frame on it.
# Environment (tests/vcan/CMakeLists.txt): AXIS_IFACE, the interface (vcan0).
set -uo pipefail
iface=${AXIS_IFACE:-}
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
[[ -n $iface ]] || fail "AXIS_IFACE is not set (run through ctest: ctest --preset host -L vcan)"

# 1. The interface.
if ! ip link show "$iface" > /dev/null 2>&1; then
  fail "no interface $iface here. On a kernel without CAN run the test inside the VM: tools/vcan-vm -- ctest --preset" \
    "host -L vcan; on a desktop: sudo modprobe vcan && sudo ip link add dev $iface type vcan && sudo ip link set up $iface"
fi
ip -br link show "$iface" | grep -Eq '[<,]UP[,>]' || fail "$iface exists but is down (sudo ip link set up $iface)"
echo "ok: $iface exists and is up"

# 2. can-utils: candump waits for one frame with our ID; cansend repeats the frame until candump has it (candump may
# not be listening yet when the first one goes out, and the VM is slow to start processes).
for tool in candump cansend; do command -v $tool > /dev/null || fail "$tool not found (apt-get install can-utils)"; done
dump=$(mktemp)
trap 'rm -f "$dump"' EXIT
timeout 20 candump -n 1 -L "$iface,123:7FF" > "$dump" 2>&1 &
dump_pid=$!
while kill -0 $dump_pid 2> /dev/null; do
  cansend "$iface" 123#DEADBEEF || fail "cansend $iface 123#DEADBEEF failed"
  sleep 0.2
done
wait $dump_pid
rc=$?
((rc != 124)) || fail "candump saw no frame 0x123 on $iface within 20 s"
((rc == 0)) || fail "candump -n 1 $iface exited with $rc: $(cat "$dump")"
grep -q " $iface 123#DEADBEEF\$" "$dump" || fail "candump printed '$(cat "$dump")', expected '$iface 123#DEADBEEF'"
echo "ok: cansend -> candump: $(cat "$dump")"

# 3. python-can (Debian's python3-can lives in /usr/bin/python3, not in a pyenv python that may come first on PATH).
[[ -x /usr/bin/python3 ]] || fail "/usr/bin/python3 not found (apt-get install python3 python3-can)"
/usr/bin/python3 - "$iface" << 'PY' || fail "python-can exchange on $iface (see above)"
import sys
try:
    import can
except ImportError as e:
    sys.exit(f"FAIL: /usr/bin/python3 cannot import can ({e}); apt-get install python3-can")
iface = sys.argv[1]
with can.Bus(interface="socketcan", channel=iface) as rx, can.Bus(interface="socketcan", channel=iface) as tx:
    rx.set_filters([{"can_id": 0x321, "can_mask": 0x7FF, "extended": False}])
    tx.send(can.Message(arbitration_id=0x111, data=[9], is_extended_id=False))  # filtered out
    tx.send(can.Message(arbitration_id=0x321, data=[1, 2, 3], is_extended_id=False))
    m = rx.recv(timeout=10.0)
    if m is None:
        sys.exit(f"FAIL: python-can: no frame 0x321 on {iface} within 10 s")
    if m.arbitration_id != 0x321 or bytes(m.data) != b"\x01\x02\x03":
        sys.exit(f"FAIL: python-can: expected 0x321 [01 02 03], got {m}")
    print(f"ok: python-can {can.__version__} on {iface}: {m}")
PY
echo "vcan smoke test passed on $iface"
