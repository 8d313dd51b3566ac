"""Every drive fault of docs/cia402.md over CAN, in lock-step (axisd --drive cia402 on vcan0, sim-drive on vcan1):
the axis reaches its safe state (fault, zero torque or the drive's quick stop) within the documented number of ticks
after the fault becomes observable, and recovers only through CLEAR_FAULT. Then the boot failures: a drive that
refuses mode 10, aborts an SDO, never answers SDOs, or is not there: a clear axis fault naming the object and the
abort code, not a hang."""
import os
import socket
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "lib"))
from axis_can import *  # noqa: E402,F403

COMMON = ("--status-rate", "0", "--setpoint-timeout", "0", "--drive", "cia402", "--drive-iface", DRIVE_IFACE)
results = []


class Rig:
    def __init__(self, drive_extra=(), axisd_extra=(), drive=True):
        self.drive = SimDrive(extra=drive_extra) if drive else None
        self.axisd = Axisd(node=1, lockstep=True, extra=COMMON + tuple(axisd_extra))
        self.b = bus()
        self.db = can.Bus(interface="socketcan", channel=DRIVE_IFACE)
        self.axisd.wait_ready(self.b)
        self.st = Stepper(self.b)

    def enable(self):
        self.st.step(1)
        request(self.b, msg(1, ENABLE), node=1)
        for _ in range(200):
            if self.st.step(1)["status"]["state"] == 1:
                return
        fail("the axis did not enable")

    def ticks_until_fault(self, limit):
        """Steps one tick at a time until STATUS reports a fault; returns (ticks, status, drive_status)."""
        for i in range(1, limit + 1):
            out = self.st.step(1)
            if out["status"]["state"] == 2:
                return i, out["status"], out.get("drive")
        fail(f"no fault within {limit} ticks")

    def drive_frames(self):
        """The drive bus's frames so far (without waiting: the drive's heartbeat never stops coming)."""
        time.sleep(0.05)
        out = []
        m = self.db.recv(timeout=0)
        while m is not None:
            out.append(m)
            m = self.db.recv(timeout=0)
        return out

    def clear_and_reenable(self, what):
        """Recovery only through CLEAR_FAULT: faulted until it, enabled again after it."""
        for _ in range(30):
            if self.st.step(1)["status"]["state"] != 2:
                fail(f"{what}: the fault cleared itself")
        r = request(self.b, msg(1, ENABLE), node=1)
        if r[1] != "error" or r[2]["name"] != "in_fault":
            fail(f"{what}: ENABLE while faulted was not refused with in_fault: {r}")
        request(self.b, msg(1, CLEAR_FAULT), node=1)
        for _ in range(200):
            s = self.st.step(1)["status"]
            if s["state"] == 0:
                break
        else:
            fail(f"{what}: CLEAR_FAULT did not bring the axis back to disabled: {s}")
        # A reset that boots the drive again (bus off, heartbeat lost) runs its SDOs between the SYNCs, in real time.
        time.sleep(0.5)
        request(self.b, msg(1, ENABLE), node=1)
        out = {}
        for i in range(1000):
            out = self.st.step(1)
            if out["status"]["state"] == 1:
                print(f"  {what}: enabled again {i + 1} ticks after CLEAR_FAULT and ENABLE")
                return
            if i % 100 == 99:
                time.sleep(0.2)
        fail(f"{what}: the axis did not enable again after CLEAR_FAULT: {out}")

    def close(self):
        self.b.shutdown()
        self.db.shutdown()
        self.axisd.stop()
        if self.drive is not None:
            self.drive.stop()


def expect_fault(name, status, limit, ticks):
    got = FAULTS[status["fault"]]
    if got != name:
        fail(f"expected fault {name}, got {got}")
    if ticks > limit:
        fail(f"{name}: safe state after {ticks} ticks (> {limit})")
    results.append((name, ticks, limit))
    print(f"{name}: axis fault after {ticks} ticks (limit {limit})")


def rpdo_fields(frames):
    """(controlword, target torque) of each RPDO1 (0x201: controlword u16, target torque i16)."""
    return [struct.unpack("<Hh", bytes(m.data)) for m in frames if m.arbitration_id == 0x201 and len(m.data) == 4]


# 1. A TPDO that stops arriving: acted on within 3 ticks; zero torque (controlword "disable operation", torque 0).
r = Rig()
try:
    r.enable()
    r.drive.cmd("drop-tpdo all")
    time.sleep(0.3)
    r.drive_frames()
    ticks, s, _ = r.ticks_until_fault(10)
    expect_fault("drive_feedback_timeout", s, 3, ticks)
    r.st.step(2)
    rpdos = rpdo_fields(r.drive_frames())
    if not rpdos or (rpdos[-1][0] & 0x0F) != 0x07 or rpdos[-1][1] != 0:
        fail(f"zero-torque reaction: the RPDO is not 'disable operation' with torque 0: {rpdos[-5:]}")
    print(f"  zero torque commanded: controlword 0x{rpdos[-1][0]:04X}, target torque {rpdos[-1][1]}")
    r.drive.cmd("drop-tpdo off")
    time.sleep(0.3)
    r.clear_and_reenable("feedback timeout")
finally:
    r.close()

# 2. The drive's own fault (EMCY with its code, statusword bit 3).
r = Rig()
try:
    r.enable()
    r.drive.cmd("fault 0x2310")
    time.sleep(0.3)
    ticks, s, d = r.ticks_until_fault(10)
    expect_fault("drive_reported", s, 2, ticks)
    d = d or r.st.step(1).get("drive")
    if d is None or d["code"] != 0x2310:
        fail(f"the drive's error code 0x2310 is not in DRIVE_STATUS: {d}")
    print(f"  DRIVE_STATUS code 0x{d['code']:04X}")
    r.clear_and_reenable("drive fault")
finally:
    r.close()

# 3. The drive's heartbeat stops: observable once the consumer time (250 ms = 250 ticks) has passed since the last
#    one; counted on the drive bus in SYNCs (one per tick).
r = Rig()
try:
    r.enable()
    r.drive_frames()
    r.drive.cmd("heartbeat off")
    time.sleep(0.3)
    syncs_since_hb, fault_at = 0, None
    for i in range(1, 600):
        out = r.st.step(1)
        for m in r.drive_frames():
            if m.arbitration_id == 0x701:
                syncs_since_hb = 0
            elif m.arbitration_id == 0x080:
                syncs_since_hb += 1
        if out["status"]["state"] == 2:
            fault_at = syncs_since_hb
            expect_fault("drive_heartbeat_lost", out["status"], 251, syncs_since_hb)
            break
    if fault_at is None:
        fail("no fault within 600 ticks of the heartbeat stopping")
    r.drive.cmd("heartbeat on")
    time.sleep(0.3)
    r.clear_and_reenable("heartbeat lost")
finally:
    r.close()

# 4. Bus off on the drive's controller (vcan has none: an error frame with CAN_ERR_BUSOFF, as a controller reports it).
r = Rig()
try:
    r.enable()
    raw = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    raw.bind((DRIVE_IFACE,))
    CAN_ERR_FLAG, CAN_ERR_BUSOFF, CAN_ERR_RESTARTED = 0x20000000, 0x00000040, 0x00000100
    raw.send(struct.pack("=IB3x8s", CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, bytes(8)))
    time.sleep(0.3)
    ticks, s, _ = r.ticks_until_fault(10)
    expect_fault("drive_bus_off", s, 2, ticks)
    raw.send(struct.pack("=IB3x8s", CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8, bytes(8)))
    time.sleep(0.3)
    raw.close()
    r.clear_and_reenable("bus off")
finally:
    r.close()

# 5. The quick-stop reaction: the master commands the drive's quick stop (controlword 0x02) on a fault.
r = Rig(axisd_extra=("--drive-reaction", "quick-stop"))
try:
    r.enable()
    request(r.b, move(1, 3000), node=1)
    r.st.step(50)
    r.drive.cmd("drop-tpdo all")
    time.sleep(0.3)
    r.drive_frames()
    ticks, s, _ = r.ticks_until_fault(10)
    expect_fault("drive_feedback_timeout", s, 3, ticks)
    r.st.step(2)
    rpdos = rpdo_fields(r.drive_frames())
    if not rpdos or (rpdos[-1][0] & 0x07) != 0x02:
        fail(f"quick-stop reaction: the RPDO's controlword is not quick stop: {rpdos[-5:]}")
    print(f"  quick stop commanded: controlword 0x{rpdos[-1][0]:04X}")
    r.drive.cmd("drop-tpdo off")
finally:
    r.close()


# 6. Boot failures: the fault names the object and the abort code; the axis keeps answering (no hang).
def boot_failure(drive_extra, obj, abort, drive=True):
    r = Rig(drive_extra=drive_extra, drive=drive)
    try:
        out = r.st.step(1)
        s, d = out["status"], out.get("drive")
        if FAULTS[s["fault"]] != "drive_boot_failed":
            fail(f"{drive_extra}: expected drive_boot_failed, got {FAULTS[s['fault']]} ({s})")
        if d is None or (obj is not None and d["code"] != obj) or d["abort"] != abort:
            fail(f"{drive_extra}: DRIVE_STATUS {d} does not name object 0x{obj or 0:04X} abort 0x{abort:08X}")
        r2 = request(r.b, msg(1, GET_PARAM, [PARAM["protocol_version"]]), node=1)
        print(f"boot failure {' '.join(drive_extra) or '(no drive)'}: object 0x{d['code']:04X}:{d['subindex']:02X}, "
              f"abort 0x{d['abort']:08X}; the axis still answers ({r2[1]})")
    finally:
        r.close()


boot_failure(("--refuse-mode-10", "readback"), 0x6061, 0x06090030)
boot_failure(("--abort-sdo", "0x6076:00=0x06020000"), 0x6076, 0x06020000)
boot_failure(("--sdo-silent",), None, 0x05040000)
boot_failure((), None, 0x05040000, drive=False)
print("ok: every drive fault reaches the safe state in time and recovers only by CLEAR_FAULT:",
      ", ".join(f"{n} {t}/{lim} ticks" for n, t, lim in results))
