"""A move commanded by a python-can client over vcan0: axisd in lock-step (the client sends the SYNCs), the
protocol's replies checked frame by frame: ACK, PARAM_VALUE, ERROR, STATUS, MOTION (docs/protocol.md)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

ax = Axisd(node=1, lockstep=True)
try:
    with bus() as b:
        ax.wait_ready(b)
        # A move while disabled is refused.
        r = request(b, move(1, 1000))
        if r[1] != "error" or r[2]["name"] != "not_enabled":
            fail(f"MOVE while disabled: expected ERROR not_enabled, got {r}")
        r = request(b, msg(1, ENABLE))
        if r[1] != "ack" or r[2]["command"] != ENABLE:
            fail(f"ENABLE: expected ACK, got {r}")
        # A parameter write is answered with the value the axis now has.
        r = request(b, set_param_f(1, PARAM["fo_pos"], 19.0))
        if r[1] != "param" or abs(r[2]["f"] - 19.0) > 1e-6:
            fail(f"SET fo_pos 19: expected PARAM_VALUE 19, got {r}")
        # 3 mm at 50 mm/s and 1 m/s^2 (DLC 8).
        r = request(b, move(1, 3000, 0.05, 1.0))
        if r[1] != "ack" or r[2]["command"] != MOVE:
            fail(f"MOVE: expected ACK, got {r}")
        last = None
        for step in range(60):  # 60 x 10 ticks
            b.send(sync(10))
            st = wait_for(b, lambda d: d[0] == 1 and d[1] == "status", what="STATUS after SYNC")
            mo = wait_for(b, lambda d: d[0] == 1 and d[1] == "motion", what="MOTION after SYNC")
            last = (st[2], mo[2])
            if st[2]["flags"] & FLAG_AT_TARGET:
                break
        st, mo = last
        print(f"after {mo['tick']} ticks: state {st['state']}, flags 0x{st['flags']:02x}, position {st['position']}, "
              f"velocity {mo['velocity']:.4f} m/s, u_c {mo['u_c']:.2f} N")
        if st["state"] != 1 or not st["flags"] & FLAG_AT_TARGET:
            fail(f"the axis did not reach the target: {st}")
        if abs(st["position"] - 3000) > 1:
            fail(f"position {st['position']} is not within one count of 3000")
        if mo["tick"] < 160:
            fail(f"at target after {mo['tick']} ticks: faster than the profile allows (>= 110 ms + settling)")
finally:
    stats = ax.stop()
print(f"axisd: {stats['ticks']} ticks, {stats['frames_handled']} frames, {stats['errors_sent']} errors sent")
if stats["ticks"] != 10 * stats["syncs"]:
    fail(f"lock-step: {stats['ticks']} ticks for {stats['syncs']} SYNCs of 10")
print("ok: python-can move")
