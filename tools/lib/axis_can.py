"""Shared helpers of the vcan tests (tests/vcan/test_*.py) and tools/hil: start axisd and sim-drive, build and parse
the setpoint protocol's frames (docs/protocol.md, docs/axis.dbc), wait for replies, step a lock-step axis."""
import json
import math
import os
import signal
import struct
import subprocess
import sys
import time

try:
    import can
except ImportError as e:  # Debian's python3-can lives in /usr/bin/python3
    sys.exit(f"FAIL: cannot import can ({e}); run with /usr/bin/python3, apt-get install python3-can")

IFACE = os.environ.get("AXIS_IFACE", "vcan0")
BIN = os.environ.get("AXIS_BIN_DIR", "build/host/bin")

ENABLE, DISABLE, CLEAR_FAULT, MOVE, SET_PARAM, GET_PARAM, HOST_HEARTBEAT = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07
STATUS, MOTION, PARAM_VALUE, ERROR, HEARTBEAT, ACK, DRIVE_STATUS = 0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16
STATES = ["disabled", "enabled", "fault", "identifying", "enabling"]
FAULTS = ["none", "feedback_invalid", "non_finite_output", "host_timeout", "drive_reported", "drive_heartbeat_lost",
          "drive_feedback_timeout", "drive_boot_failed", "drive_bus_off", "drive_enable_timeout", "drive_state_lost",
          "following_error", "stall", "encoder_glitch", "stream_timeout"]
DRIVE_IFACE = os.environ.get("AXIS_DRIVE_IFACE", "vcan1")  # the drive's own bus (docs/cia402.md)
ERRORS = ["none", "wrong_length", "unknown_command", "unknown_parameter", "out_of_range", "not_finite",
          "not_enabled", "outside_soft_limits", "rejected", "read_only", "in_fault", "remote_frame", "busy",
          "stream_refused"]
# The setpoint stream (protocol version 4; firmware/protocol/stream_frames.hpp, docs/tracking.md "Over CAN").
STREAM_BEGIN, STREAM_POINT, STREAM_LAST, STREAM_ABORT, STREAM_STATUS = 0x08, 0x09, 0x0A, 0x0B, 0x17
STREAM_PUSH = ["ok", "not_started", "invalid", "overrun", "gap", "late", "after_end"]  # stream_refused's detail
STREAM_STATES = ["idle", "armed", "running", "finished", "held"]
FLAG_STREAM_ACTIVE, FLAG_STREAM_HELD = 0x40, 0x80
FLAG_AT_TARGET = 0x02
FLAG_ERRORS_SUPPRESSED = 0x20
PARAM = {"kp": 0, "kd": 1, "fo_pos": 3, "soft_limit_max_counts": 10, "status_rate_hz": 12, "protocol_version": 31}


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def can_id(node, cmd):
    return (node << 5) | cmd


def msg(node, cmd, data=b"", **kw):
    return can.Message(arbitration_id=can_id(node, cmd), data=bytes(data), is_extended_id=False, **kw)


def sync(ticks=1):
    return can.Message(arbitration_id=0x001, data=b"" if ticks == 1 else struct.pack("<H", ticks), is_extended_id=False)


def move(node, target_counts, v_mps=None, a_mps2=None):
    data = struct.pack("<i", target_counts)
    if v_mps is not None or a_mps2 is not None:
        data += struct.pack("<HH", round((v_mps or 0) / 1e-4), round((a_mps2 or 0) / 1e-3))
    return msg(node, MOVE, data)


def stream_begin(node, start, period_ticks=1, timeout_10ticks=0, start_on_sync=False, velocity_shift=0):
    flags = (1 if start_on_sync else 0) | (velocity_shift << 4)
    return msg(node, STREAM_BEGIN, struct.pack("<IHBB", start, period_ticks, timeout_10ticks, flags))


def stream_point(node, sequence, position_counts, velocity=None, last=False):
    """STREAM_POINT (or STREAM_LAST): DLC 6, or DLC 8 with the velocity in 2^velocity_shift counts/s."""
    data = struct.pack("<Hi", sequence, position_counts)
    if velocity is not None:
        data += struct.pack("<h", velocity)
    return msg(node, STREAM_LAST if last else STREAM_POINT, data)


def set_param_f(node, pid, value):
    return msg(node, SET_PARAM, struct.pack("<B3xf", pid, value))


def set_param_i(node, pid, value):
    return msg(node, SET_PARAM, struct.pack("<B3xi", pid, value))


def decode(m):
    """An axis -> host frame as (node, kind, fields), or None."""
    if m.is_extended_id or m.is_error_frame or m.is_remote_frame:
        return None
    node, cmd, d = m.arbitration_id >> 5, m.arbitration_id & 0x1F, bytes(m.data)
    if cmd == STATUS and len(d) == 8:
        state, fault, flags, last_error, pos = struct.unpack("<BBBBi", d)
        return node, "status", dict(state=state, fault=fault, flags=flags, last_error=last_error, position=pos)
    if cmd == MOTION and len(d) == 8:
        v, u, uc, tick = struct.unpack("<hhhH", d)
        return node, "motion", dict(velocity=v * 1e-4, u=u * 0.01, u_c=uc * 0.01, tick=tick)
    if cmd == ERROR and len(d) == 4:
        return node, "error", dict(code=d[0], name=ERRORS[d[0]] if d[0] < len(ERRORS) else "?", command=d[1],
                                   param=d[2], detail=d[3])
    if cmd == ACK and len(d) == 1:
        return node, "ack", dict(command=d[0])
    if cmd == PARAM_VALUE and len(d) == 8:
        return node, "param", dict(id=d[0], f=struct.unpack("<f", d[4:])[0], i=struct.unpack("<i", d[4:])[0])
    if cmd == HEARTBEAT and len(d) == 2:
        return node, "heartbeat", dict(state=d[0], counter=d[1])
    if cmd == STREAM_STATUS and len(d) == 8:
        state, accepted, under, gaps, late, over, invalid = struct.unpack("<BHBBBBB", d)
        return node, "stream", dict(state=state, accepted=accepted, underruns=under, gaps=gaps, late=late,
                                    overruns=over, invalid=invalid)
    if cmd == DRIVE_STATUS and len(d) == 8:
        code, sub, abort = struct.unpack("<HBI", d[1:])
        return node, "drive", dict(state=d[0] & 0x0F, fault=d[0] >> 4, code=code, subindex=sub, abort=abort)
    return None


def bus(**kw):
    return can.Bus(interface="socketcan", channel=IFACE, **kw)


def wait_for(b, pred, timeout_s=10.0, what="a reply"):
    """Receives until pred(decoded) is true; returns that decoded frame (fails the test on timeout)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = b.recv(timeout=max(0.0, end - time.monotonic()))
        if m is None:
            break
        d = decode(m)
        if d is not None and pred(d):
            return d
    fail(f"no {what} within {timeout_s} s")


def drain(b):
    """Discards what the socket has queued: a socket that was not read for a while (the status stream keeps coming)
    may have a full receive queue, and the kernel would drop the reply we are about to wait for."""
    while b.recv(timeout=0) is not None:
        pass


def request(b, m, node=1, timeout_s=10.0):
    """Sends a command and returns the node's ACK, ERROR or PARAM_VALUE reply to it."""
    drain(b)
    b.send(m)
    return wait_for(b, lambda d: d[0] == node and d[1] in ("ack", "error", "param"), timeout_s,
                    f"reply to 0x{m.arbitration_id:03X}")


class Axisd:
    """An axisd process; stop() sends SIGTERM and returns its --stats-json statistics."""

    def __init__(self, node=1, lockstep=False, extra=(), iface=None):
        self.stats_path = os.path.abspath(f"axisd-stats-{os.getpid()}-{node}.json")
        cmd = [os.path.join(BIN, "axisd"), "--iface", iface or IFACE, "--node", str(node), "--stats-json",
               self.stats_path, "--quiet"]
        if lockstep:
            cmd.append("--lockstep")
        cmd += list(extra)
        self.proc = subprocess.Popen(cmd)
        self.node = node

    def wait_ready(self, b, timeout_s=60.0):
        """Polls GET_PARAM protocol_version until the node answers (the process needs a moment to start)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                fail(f"axisd (node {self.node}) exited with {self.proc.returncode}")
            b.send(msg(self.node, GET_PARAM, [PARAM["protocol_version"]]))
            # Each attempt is bounded in time, not by a quiet bus: a node that streams STATUS (--status-rate) keeps
            # the bus busy, and a request sent before the node opened its socket is lost and must be sent again.
            attempt_end = min(time.monotonic() + 0.3, end)
            while (left := attempt_end - time.monotonic()) > 0:
                m = b.recv(timeout=left)
                if m is None:
                    break
                d = decode(m)
                if d and d[0] == self.node and d[1] == "param" and d[2]["id"] == PARAM["protocol_version"]:
                    return
        fail(f"axisd node {self.node} did not answer within {timeout_s} s")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                fail(f"axisd node {self.node} did not stop on SIGTERM")
        if self.proc.returncode != 0:
            fail(f"axisd node {self.node} exited with {self.proc.returncode}")
        with open(self.stats_path) as f:
            stats = json.load(f)
        os.unlink(self.stats_path)
        return stats


class SimDrive:
    """A sim-drive process (a simulated CiA 402 drive, tools/sim_drive) on the drive bus; cmd() writes one of its
    run-time commands to its stdin; stop() ends it and returns its --stats-json statistics."""

    def __init__(self, node=1, lockstep=True, extra=(), iface=None):
        self.stats_path = os.path.abspath(f"sim-drive-stats-{os.getpid()}-{node}.json")
        cmd = [os.path.join(BIN, "sim-drive"), "--iface", iface or DRIVE_IFACE, "--node", str(node), "--stats-json",
               self.stats_path]
        if lockstep:
            cmd.append("--lockstep")
        cmd += list(extra)
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, text=True)
        self.node = node

    def cmd(self, line):
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def stop(self):
        if self.proc.poll() is None:
            try:
                self.cmd("quit")
            except BrokenPipeError:
                pass
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                fail(f"sim-drive node {self.node} did not stop on quit")
        stats = None
        if os.path.exists(self.stats_path):
            with open(self.stats_path) as f:
                stats = json.load(f)
            os.unlink(self.stats_path)
        return stats


class Stepper:
    """Drives a lock-step axisd tick by tick on the host bus: step() sends one SYNC and returns the STATUS, MOTION
    (and DRIVE_STATUS, if any) that the node answers it with. Run axisd with --status-rate 0, so that the answer to
    the SYNC is the only pair."""

    def __init__(self, b, node=1):
        self.b, self.node = b, node

    def step(self, ticks=1, timeout_s=30.0):
        drain(self.b)
        self.b.send(sync(ticks))
        out = {}
        end = time.monotonic() + timeout_s
        while "motion" not in out:
            m = self.b.recv(timeout=max(0.0, end - time.monotonic()))
            if m is None:
                fail(f"no STATUS/MOTION after a SYNC within {timeout_s} s")
            d = decode(m)
            if d is None or d[0] != self.node:
                continue
            if d[1] in ("status", "drive"):
                out[d[1]] = d[2]
            elif d[1] == "motion" and "status" in out:  # a MOTION belongs to the STATUS before it
                out["motion"] = d[2]
        return out
