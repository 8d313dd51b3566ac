"""The soak over CAN (docs/testing.md "Soak"; run by `tools/soak --vcan` and, short, by tests/vcan/test_vcan_soak.py):
the XY stage as in tools/hil, two axisd (X node 1, Y node 2 on vcan0, lock-step, each the CiA 402 master of its
drive) and two sim-drive (X on vcan1, Y on vcan2), driven by this host for a stated simulated time in bursts of SYNC
ticks. The scenario is axis-soak's (tools/axis_soak/main.cpp): heartbeats every 10 ms, random moves inside the soft
limits, parameter writes (one in three refused, then read back), a malformed frame every 100 ms, a background of
frames for other nodes, and faults injected through sim-drive's stdin (the drive's own fault, lost TPDOs, a lost
heartbeat), then cleared with CLEAR_FAULT and ENABLE.

Checked: every burst advances each node by exactly its ticks (no missed tick), every command gets its own reply
(ACK, ERROR or PARAM_VALUE, in order, the expected one) before the node's STATUS, a refused write leaves the value
as it was; every tick, inside axisd (tools/common/tick_invariants.hpp, its stats JSON): the command finite and within
the torque limit, a valid state, no torque while faulted, the target inside the soft limits; at the end no frame lost
in any receive queue (axisd's host and drive sockets, sim-drive's). Prints the figures; exit 0 when all held."""
import argparse
import json
import os
import random
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from axis_can import *  # noqa: E402,F403

AXES = ((1, "vcan1"), (2, "vcan2"))  # (node on vcan0, its drive's bus)
SOFT_LIMIT = 50_000  # counts: +-50 mm, as axis-soak
TORQUE_LIMIT_N = 100.0
P_SOFT_MIN, P_SOFT_MAX, P_TIMEOUT_ACTION = 9, 10, 14


class Drive:
    """sim-drive in lock-step; inject() writes a run-time command to its stdin and waits for its answer, so that the
    command is in effect before the next SYNC."""

    def __init__(self, iface, stats_path):
        self.stats_path = stats_path
        self.proc = subprocess.Popen([os.path.join(BIN, "sim-drive"), "--iface", iface, "--node", "1", "--lockstep",
                                      "--heartbeat-ms", "10", "--stats-json", stats_path],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def inject(self, line):
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        answer = self.proc.stdout.readline().strip()
        if not answer.startswith("ok"):
            fail(f"sim-drive refused '{line}': {answer}")

    def stop(self):
        try:
            self.proc.stdin.write("quit\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            pass
        self.proc.wait(timeout=30)
        with open(self.stats_path) as f:
            stats = json.load(f)
        os.unlink(self.stats_path)
        return stats


class AxisState:
    def __init__(self, node, drive):
        self.node, self.drive = node, drive
        self.tick = None  # the last MOTION tick (16 bits)
        self.state, self.u_c = 0, 0.0
        self.expect = []  # (command byte, expected reply kind or None, check) in the order sent
        self.fault_kind, self.fault_until = None, 0
        self.fo = None  # f_o+ as last accepted
        self.n = dict(moves=0, writes=0, writes_refused=0, faults_injected=0, faults_latched=0, clear_faults=0)


def hits(t, n, period, phase=0):
    """Whether one of the ticks t .. t+n-1 is phase modulo period."""
    return (phase - t) % period < n


def run(args):
    rng = random.Random(args.seed)
    burst = args.burst
    total_ticks = int(args.minutes * 60_000)
    tag = f"{os.getpid()}"
    drives = [Drive(iface, os.path.abspath(f"soak-drive-{tag}-{node}.json")) for node, iface in AXES]
    common = ("--status-rate", "0", "--setpoint-timeout", "200", "--drive", "cia402", "--drive-heartbeat-ms", "10",
              "--drive-consumer-ms", "50")
    daemons = [Axisd(node=node, lockstep=True, extra=common + ("--drive-iface", iface)) for node, iface in AXES]
    b = bus()
    axes = [AxisState(node, d) for (node, _), d in zip(AXES, drives)]
    for a, d in zip(axes, daemons):
        d.wait_ready(b)
        for pid, value in ((P_SOFT_MIN, -SOFT_LIMIT), (P_SOFT_MAX, SOFT_LIMIT), (P_TIMEOUT_ACTION, 2)):
            r = request(b, set_param_i(a.node, pid, value), node=a.node)
            if r[1] != "param" or r[2]["i"] != value:
                fail(f"node {a.node}: parameter {pid} = {value} refused: {r}")
        r = request(b, msg(a.node, GET_PARAM, [PARAM["fo_pos"]]), node=a.node)
        a.fo = r[2]["f"]
    drain(b)

    fig = dict(ticks=0, missed_ticks=0, host_violations=0, commands=0, answered=0, unanswered=0, garbage=0,
               frames_sent=0)
    first = []

    def violate(what):
        fig["host_violations"] += 1
        if not first:
            first.append(f"tick {fig['ticks']}: {what}")

    start = time.monotonic()
    t = 0
    while t < total_ticks:
        n = min(burst, total_ticks - t)
        out = []

        def command(a, frame, kind=None, check=None):
            out.append(frame)
            a.expect.append((frame.arbitration_id & 0x1F, kind, check))
            fig["commands"] += 1

        for _ in range(n // 2):  # the background: a frame every other tick for other nodes, or an extended id
            if rng.randrange(4) == 0:
                g = can.Message(arbitration_id=rng.getrandbits(29), is_extended_id=True)
            else:
                g = can.Message(arbitration_id=((3 + rng.randrange(61)) << 5) | rng.randrange(32),
                                is_extended_id=False)
            g.data = bytes(rng.getrandbits(8) for _ in range(rng.randrange(9)))
            g.dlc = len(g.data)
            out.append(g)
            fig["garbage"] += 1
        for a in axes:
            out.append(msg(a.node, HOST_HEARTBEAT))
            every_100 = hits(t, n, 100)
            if a.state == 0 and every_100:
                command(a, msg(a.node, ENABLE))
            if a.state == 2 and a.fault_kind is None and every_100:
                command(a, msg(a.node, CLEAR_FAULT), "ack")
                a.n["clear_faults"] += 1
            if a.state == 1 and rng.random() < n / 400:
                target = rng.randrange(-SOFT_LIMIT, SOFT_LIMIT + 1)
                command(a, move(a.node, target, 0.01 + 0.1 * rng.randrange(100) / 100,
                                0.5 + 2.0 * rng.randrange(100) / 100))
                a.n["moves"] += 1
            if rng.random() < n / 3000:  # a parameter write: f_o+ valid, or refused and read back unchanged
                a.n["writes"] += 1
                if rng.randrange(3) == 0:
                    a.n["writes_refused"] += 1
                    command(a, set_param_f(a.node, PARAM["fo_pos"], -1.0), "error")
                    expected = a.fo
                    command(a, msg(a.node, GET_PARAM, [PARAM["fo_pos"]]), "param",
                            lambda f, e=expected: f["f"] == e or f"refused write changed f_o+ to {f['f']}")
                else:
                    a.fo = struct.unpack("<f", struct.pack("<f", 18.0 + rng.randrange(30) / 10))[0]
                    command(a, set_param_f(a.node, PARAM["fo_pos"], a.fo), "param",
                            lambda f, e=a.fo: f["f"] == e or f"f_o+ = {e} read back as {f['f']}")
            if a.fault_kind is None and a.state == 1 and rng.random() < n * args.faults_per_minute / 60000:
                a.fault_kind = rng.randrange(3)
                a.fault_until = t + 50 + rng.randrange(250)
                a.n["faults_injected"] += 1
                a.drive.inject(("fault 0x2310", f"drop-tpdo {2 + rng.randrange(3)}", "heartbeat off")[a.fault_kind])
            if a.fault_kind is not None and t >= a.fault_until:
                a.drive.inject("heartbeat on" if a.fault_kind == 2 else "drop-tpdo off")
                if a.state == 2:
                    a.n["faults_latched"] += 1
                a.fault_kind = None
        if hits(t, n, 100, 70):  # every 100 ms a malformed MOVE: wrong_length
            a = axes[rng.randrange(len(axes))]
            bad = move(a.node, 0)
            bad.data, bad.dlc = bad.data[:3], 3
            command(a, bad, "error", lambda f: f["name"] == "wrong_length" or f"malformed MOVE answered {f['name']}")
        for m in out:
            b.send(m)
            fig["frames_sent"] += 1
        b.send(sync(n))
        t += n
        fig["ticks"] = t
        collect(b, axes, n, fig, violate)
        if t % 60_000 < n:  # every simulated minute, so that a long run that is cut short still tells its story
            print(f"vcan soak: {t / 60_000:.0f} of {total_ticks / 60_000:.0f} simulated min, {t} ticks, "
                  f"{fig['missed_ticks']} missed, {fig['host_violations']} violations, {fig['commands']} commands, "
                  f"{fig['unanswered']} unanswered, {time.monotonic() - start:.0f} s wall", file=sys.stderr, flush=True)
    wall = time.monotonic() - start

    stats = [d.stop() for d in daemons]
    dstats = [d.stop() for d in drives]
    lost = 0
    for s in stats:
        lost += s["bus_rx_dropped"] + s["tx_dropped"] + s["drive"]["bus_rx_dropped"]
        if s["ticks"] != total_ticks:
            violate(f"node {s['node']} ran {s['ticks']} ticks of {total_ticks}")
            fig["missed_ticks"] += abs(total_ticks - s["ticks"])
    for s in dstats:
        lost += s["bus"]["rx_dropped"] + s["tx_failed"]
    violations = fig["host_violations"] + sum(s["invariant_violations"] for s in stats)
    first += [f"node {s['node']}: {s['first_violation']}" for s in stats if s["invariant_violations"]]
    if lost:
        first.append(f"{lost} frames lost")
    result = dict(simulated_minutes=round(total_ticks / 60_000, 3), ticks=total_ticks, burst_ticks=burst,
                  missed_ticks=fig["missed_ticks"], violations=violations, commands=fig["commands"],
                  answered=fig["answered"], unanswered=fig["unanswered"], garbage_sent=fig["garbage"],
                  frames_sent=fig["frames_sent"], lost_frames=lost,
                  largest_command_N=max(s["largest_command_N"] for s in stats),
                  feedback_missed=[s["drive"]["feedback_missed"] for s in stats], wall_s=round(wall, 1),
                  ticks_per_wall_s=round(total_ticks / wall), first_violation=first[0] if first else "",
                  axes=[dict(node=a.node, final_counts=s["position_counts"], state=s["state"], **a.n)
                        for a, s in zip(axes, stats)])
    ok = violations == 0 and lost == 0 and fig["missed_ticks"] == 0 and fig["unanswered"] == 0
    if args.json:
        print(json.dumps(result))
    else:
        print(f"simulated time     {total_ticks / 60_000:.2f} min ({total_ticks} ticks per axis in bursts of {burst}, "
              f"{result['ticks_per_wall_s']} ticks/s of wall time), missed ticks {fig['missed_ticks']}")
        print(f"invariant checks   {violations} violations{', first: ' + first[0] if first else ''}")
        print(f"host frames        {fig['frames_sent']} sent ({fig['commands']} commands, {fig['garbage']} "
              f"background), {fig['answered']} answered, {fig['unanswered']} unanswered, {lost} lost")
        print(f"largest |u_c|      {result['largest_command_N']:.2f} N (limit {TORQUE_LIMIT_N:.0f} N); TPDOs missed "
              f"(injected) {result['feedback_missed']}")
        for a, s in zip(axes, stats):
            print(f"axis node {a.node}        {a.n['moves']} moves, {a.n['writes']} writes ({a.n['writes_refused']} "
                  f"refused), {a.n['faults_injected']} faults injected ({a.n['faults_latched']} latched), "
                  f"{a.n['clear_faults']} CLEAR_FAULTs, final {s['position_counts']} counts, {s['state']}")
    return 0 if ok else 1


def collect(b, axes, n, fig, violate):
    """After a SYNC of n ticks: each node's replies (in order, before its STATUS), then its STATUS/MOTION pair."""
    by_node = {a.node: a for a in axes}
    done, status = set(), {}
    end = time.monotonic() + 60.0  # lost TPDOs cost axisd up to 2 s each in lock-step
    while len(done) < len(axes):
        m = b.recv(timeout=max(0.0, end - time.monotonic()))
        if m is None:
            fail(f"tick {fig['ticks']}: no STATUS/MOTION from nodes {sorted(set(by_node) - done)} within 60 s")
        d = decode(m)
        if d is None or d[0] not in by_node:
            continue
        a, kind, f = by_node[d[0]], d[1], d[2]
        if kind in ("ack", "error", "param"):
            if not a.expect:
                violate(f"node {a.node}: a reply to nothing: {kind} {f}")
                continue
            cmd, want, check = a.expect.pop(0)
            fig["answered"] += 1
            got = f.get("command", cmd) if kind != "param" else cmd
            if got != cmd or (want is not None and kind != want):
                violate(f"node {a.node}: command 0x{cmd:02X} answered {kind} {f}")
            elif check is not None and check(f) is not True:
                violate(f"node {a.node}: {check(f)}")
        elif kind == "status":
            status[a.node] = f
        elif kind == "motion" and a.node in status:
            st = status.pop(a.node)
            if a.tick is not None and (f["tick"] - a.tick) % 65536 != n:
                fig["missed_ticks"] += 1
                violate(f"node {a.node}: a SYNC of {n} ticks advanced it by {(f['tick'] - a.tick) % 65536}")
            a.tick, a.state, a.u_c = f["tick"], st["state"], f["u_c"]
            if a.state > 4 or abs(a.u_c) > TORQUE_LIMIT_N + 0.01 or (a.state == 2 and a.u_c != 0.0):
                violate(f"node {a.node}: state {a.state} with u_c {a.u_c} N")
            if a.expect:
                fig["unanswered"] += len(a.expect)
                violate(f"node {a.node}: {len(a.expect)} commands unanswered at its STATUS")
                a.expect.clear()
            done.add(a.node)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=1.0, help="simulated minutes [default 1]")
    ap.add_argument("--seed", type=int, default=1, help="the scenario's random seed [default 1]")
    ap.add_argument("--burst", type=int, default=10, help="ticks per SYNC (1..1000) [default 10: 10 ms]")
    ap.add_argument("--faults-per-minute", type=float, default=1.0,
                    help="faults injected per axis and simulated minute, on average [default 1, as axis-soak]")
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = ap.parse_args()
    if not (0 < args.minutes <= 24 * 60) or not (1 <= args.burst <= 1000) or not (0 <= args.faults_per_minute <= 600):
        ap.error("--minutes must be in (0, 1440], --burst in 1..1000, --faults-per-minute in [0, 600]")
    sys.exit(run(args))


if __name__ == "__main__":
    main()
