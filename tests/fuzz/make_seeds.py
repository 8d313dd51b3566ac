#!/usr/bin/env python3
"""Writes the seed corpora of tests/fuzz/corpus/<target>/: a few valid and edge inputs per target, in the byte layout
each target's fuzz::Reader reads (front to back, little-endian). Run it again after changing a target's layout; the
regress-* files (crashes found by fuzzing, fixed) are kept as they are."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
NODE = 5


def u8(*v): return bytes(x & 0xFF for x in v)
def u16(v): return struct.pack('<H', v & 0xFFFF)
def u32(v): return struct.pack('<I', v & 0xFFFFFFFF)
def f32(v): return struct.pack('<f', v)
def f32bits(b): return struct.pack('<I', b)


NAN, INF = f32bits(0x7FC00000), f32bits(0x7F800000)
NINF, DENORM, FMAX = f32bits(0xFF800000), f32bits(0x00000001), f32bits(0x7F7FFFFF)


def frame(id_, data=b'', length=None, flags=0):
    """fuzz::Reader::frame(): flags, id, len, 8 data bytes (64 with FD)."""
    n = 64 if flags & 4 else 8
    return u8(flags) + u32(id_) + u8(len(data) if length is None else length) + data.ljust(n, b'\0')[:n]


def cid(node, cmd): return node << 5 | cmd


def write(target, name, data):
    d = os.path.join(HERE, 'corpus', target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), 'wb') as f:
        f.write(data)


def protocol():
    tail_plain = u8(NODE) + f32(0.01) + f32(1.5) + f32(-2.0) + u16(7) + u32(1000) + f32(0.1) + f32(2.0) + \
        u8(0) + f32(2.825e4) + u16(1) + u8(1, 0, 0, 4) + u32(-5) + u8(3, 1) + u16(0x1234)
    tail_edge = u8(63) + NAN + INF + NINF + u16(0xFFFF) + u32(0x80000000) + NAN + FMAX + \
        u8(31) + NAN + u16(0) + u8(2, 7, 255, 255) + u32(0x7FFFFFFF) + u8(4, 4) + u32(0x607100) + u32(0x06090030)
    seeds = {
        'enable': frame(cid(NODE, 1)),
        'move4': frame(cid(NODE, 4), u32(1000)),
        'move8': frame(cid(NODE, 4), u32(-1000) + u16(1000) + u16(2000)),
        'move_bad_len': frame(cid(NODE, 4), u32(1), length=5),
        'set_kp': frame(cid(NODE, 5), u8(0, 0, 0, 0) + f32(2.825e4)),
        'set_kp_nan': frame(cid(NODE, 5), u8(0, 0, 0, 0) + NAN),
        'set_kp_over': frame(cid(NODE, 5), u8(0, 0, 0, 0) + f32(2e9)),
        'set_readonly': frame(cid(NODE, 5), u8(17, 0, 0, 0) + f32(1e-6)),
        'set_reserved': frame(cid(NODE, 5), u8(12, 1, 0, 0) + u32(10)),
        'get_param': frame(cid(NODE, 6), u8(31)),
        'get_unknown': frame(cid(NODE, 6), u8(200)),
        'sync1': frame(cid(0, 1)),
        'sync_n': frame(cid(0, 1), u16(100)),
        'sync_zero': frame(cid(0, 1), u16(0)),
        'remote': frame(cid(NODE, 1), flags=2),
        'extended': frame(cid(NODE, 1), flags=1),
        'fd': frame(cid(NODE, 5), u8(0, 0, 0, 0) + f32(1.0), length=8, flags=4),
        'id_over_mask': frame(0x12345, u8(1)),
        'status': frame(cid(NODE, 0x10), u8(1, 0, 3, 0) + u32(123456)),
        'motion': frame(cid(NODE, 0x11), u16(-32768) + u16(32767) + u16(100) + u16(9)),
        'param_value_unknown': frame(cid(NODE, 0x12), u8(99, 0, 0, 0) + u32(1)),
        'error': frame(cid(NODE, 0x13), u8(8, 5, 0, 16)),
        'heartbeat': frame(cid(NODE, 0x14), u8(1, 200)),
        'ack': frame(cid(NODE, 0x15), u8(4)),
        'drive_status_boot': frame(cid(NODE, 0x16), u8(0x44, 0x71, 0x60, 0x00) + u32(0x06090030)),
        'drive_status_emcy': frame(cid(NODE, 0x16), u8(0x14, 0x10, 0x23, 0) + u32(0)),
    }
    for i, (name, data) in enumerate(seeds.items()):
        write('fuzz_protocol', name, data + u8(NODE) + (tail_edge if i % 2 else tail_plain))


def node():
    def sel(cmd):  # next_frame's selector for one of the node's commands 1..7
        return next(s for s in range(128, 192) if 1 + s % 7 == cmd)

    def simple(cmd): return u8(0, sel(cmd), 1)  # op, sel, shape (len 0)

    def move(target, limits=False): return u8(0, sel(4), 2 | (1 if limits else 0)) + u32(target) + \
        (u16(500) + u16(2000) if limits else u32(0))

    def set_param(pid, bits, boundary=False):
        return u8(0, sel(5), 0x30 | 0) + u8(pid) + u32(bits) if not boundary else u8(0, sel(5), 0x10) + u8(pid) + \
            u32(bits)

    def set_raw(pid, bits): return u8(0, sel(5), 0x30) + u8(pid) + u32(bits)
    def get(pid): return u8(0, sel(6), 1) + u8(pid)
    def ticks(n, batch=False): return b''.join(u8(160 + 7 | (8 if batch else 0), 31) for _ in range(n // 8))
    seeds = {
        'enable_move': simple(1) + ticks(16) + move(2000) + ticks(800),
        'enable_move_limits': simple(1) + move(-3000, True) + ticks(400, True),
        'get_all': b''.join(get(p) for p in list(range(19)) + [31, 40]) + ticks(8),
        'set_boundaries': simple(1) + b''.join(set_param(p, k, True) for p in range(19) for k in (0, 1, 2, 5)) +
        ticks(64),
        'soft_limits_then_move': set_raw(9, -100) + set_raw(10, 100) + ticks(8) + simple(1) + move(1000) +
        move(-50) + ticks(200),
        'timeout_fault': set_raw(13, 5) + set_raw(14, 2) + simple(7) + simple(1) + ticks(40) + simple(3) +
        ticks(8),
        'flood_errors': b''.join(u8(0, 0x80 + i % 60, 0xFF) for i in range(40)) + ticks(16),
        'queue_full': simple(1) + b''.join(move(i * 10) for i in range(20)) + ticks(8),
        'sync_and_garbage': u8(0, 193, 0, 0) + u8(0, 195, 3) + u8(0, 240) + frame(0x1FFFFFFF, b'\xff' * 8, 8, 1) +
        ticks(8),
    }
    for name, data in seeds.items():
        write('fuzz_node', name, data)


def cia402():
    def cycle(u=0): return u8(96, u)  # begin_cycle, read_feedback, command_torque(u) (no frame)
    def answer(how=0, v=0, wrong=0): return u8(0, 0, how) + u16(v) + u32(wrong)  # frame op, kind answer
    def tpdo(state, pos, u): return u8(97, 4, state) + u32(pos) + u8(u)  # cycle with TPDO1 in it
    config = u8(0, 0, 1, 3)  # defaults (short timeouts), node 1, 2 misses, Kt 1
    def boot_of(steps): return u8(2, 2) + b''.join(cycle() + answer(v=10000) for _ in range(steps)) + cycle() + \
        u8(0, 0x83)
    boot = boot_of(27)  # the SDO steps without the velocity TPDO (32 with it)
    run = u8(180) + b''.join(tpdo(s, 1000 + i, 20) for i, s in enumerate([1, 2, 3, 4] + [4] * 30))
    seeds = {
        'boot_and_run': config + boot + run,
        'boot_velocity_tpdo': u8(1, 0, 1, 3) + boot_of(32) + run,
        'boot_abort': config + u8(2, 2) + cycle() + answer(0xC0, 0, 0x06020000) + cycle() * 8,
        'boot_timeout': config + u8(2, 2) + cycle() * 12,
        'no_bootup': config + cycle() * 30,
        'emcy_in_run': config + boot + run + u8(0, 6) + u16(0x2310) + u8(1) + cycle() * 4 + u8(182) + cycle() * 6,
        'heartbeat_stopped': config + boot + run + u8(0, 3, 4) + cycle() * 4,
        'bus_off': config + boot + run + u8(179, 3) + cycle() * 4,
        'wild_torque': config + boot + u8(180) + b''.join(u8(99, 4, 4) + u32(5) + FMAX for _ in range(8)),
    }
    for name, data in seeds.items():
        write('fuzz_cia402', name, data)


def drive_node():
    def sdo(index, sub=0, up=True, size=4, value=0):
        return u8(0, 3 | (0x80 if up else 0)) + u8(OBJ.index(index), sub, size) + u32(value)
    OBJ = [0x1000, 0x1001, 0x1017, 0x1018, 0x1400, 0x1401, 0x1600, 0x1601, 0x1800, 0x1801, 0x1802, 0x1A00, 0x1A01,
           0x1A02, 0x603F, 0x6040, 0x6041, 0x605A, 0x6060, 0x6061, 0x6064, 0x606C, 0x6071, 0x6072, 0x6076, 0x6077,
           0x607E, 0x6502, 0x2000, 0x1403, 0x1A03]
    def nmt(k): return u8(0, 0, k)
    def sync(): return u8(0, 1)
    def rpdo(cw): return u8(0, 5, cw) + u16(100) + u32(0)  # RPDO1, controlword index into the table
    cfg = u8(0, 0, 2)
    seeds = {
        'reads': cfg + b''.join(sdo(i) for i in OBJ),
        'cst_run': cfg + sdo(0x6060, up=False, size=1, value=10) + nmt(0) + b''.join(rpdo(c) + sync()
                                                                                     for c in (0, 1, 2, 2, 2, 2)),
        'remap_tpdo1': cfg + sdo(0x1800, 1, False, 4, 0x80000181) + sdo(0x1A00, 0, False, 1, 0) +
        sdo(0x1A00, 1, False, 4, 0x60410010) + sdo(0x1A00, 0, False, 1, 1) + sdo(0x1800, 1, False, 4, 0x181) +
        nmt(0) + sync() * 3,
        'fault_reset': cfg + nmt(0) + u8(201) + u16(0x2310) + rpdo(5) + sync() + rpdo(3) + sync(),
        'delay_then_stop': u8(8, 0, 0) + nmt(0) + u8(251, 1) + u8(74) + nmt(1) + sync(),
        'quick_stop': cfg + nmt(0) + b''.join(rpdo(c) + sync() for c in (0, 1, 2, 4, 4, 4)),
        'time_and_heartbeat': u8(3, 0, 0) + u32(10000) + u16(1000) + u16(1) + u8(0x80) + u8(200) + u16(5000) * 1,
    }
    for name, data in seeds.items():
        write('fuzz_drive_node', name, data)


def error_frame():
    ERR_FLAG, CRTL, BUSOFF, RESTARTED, CNT = 0x20000000, 0x4, 0x40, 0x100, 0x200

    def f(can_id, d1=0, tx=0, rx=0): return u32(can_id) + u8(8) + u8(0, d1, 0, 0, 0, 0, tx, rx)
    seeds = {
        'warning': u8(0) + f(ERR_FLAG | CRTL, 0x04),
        'passive_then_active': u8(0) + f(ERR_FLAG | CRTL, 0x10) + f(ERR_FLAG | CRTL, 0x40),
        'bus_off_restart': u8(1) + f(ERR_FLAG | BUSOFF) + f(ERR_FLAG | RESTARTED),
        'counts': u8(2) + f(ERR_FLAG | CNT | CRTL, 0x08, 130, 5),
        'not_error': u8(3) + f(0x123, 0xFF),
        'everything': u8(0) + f(0xFFFFFFFF, 0xFF, 255, 255),
    }
    for name, data in seeds.items():
        write('fuzz_error_frame', name, data)


def params():
    def seed(kind, mask, values=b'', tail=b''):
        return u8(kind) + u32(mask & 0xFFFFFFFF) + u32(mask >> 32) + values + tail
    ticks = b''.join(u8(0x80 | (i & 1)) + u32(i * 37) + f32(0.001) + u8(i) for i in range(40))
    seeds = {
        'shipped_float': seed(4, 0, u8(1), u8(0) + ticks),
        'shipped_fixed': seed(4, 0, u8(1), u8(1) + ticks),
        'none_fixed': seed(0, 0, u8(0), u8(1) + ticks),
        'rate_nan': seed(4, 1, NAN + u8(1), u8(0) + ticks),
        'kp_inf': seed(3, 1 << 2, INF + u8(1), u8(0)),
        'kd_denormal': seed(3, 1 << 3, DENORM + u8(1), u8(0) + ticks),
        'no_certificate_big_gains': seed(3, (1 << 61) | (1 << 2) | (1 << 3), f32(1e9) + f32(1e9) + u8(1),
                                         u8(0) + ticks),
        'negative_delay': seed(4, 1 << 28, u8(1) + u32(-1), u8(0) + ticks),
        'torque_limit_tiny': seed(2, 1 << 23, u8(0) + f32(1e-9), u8(1) + ticks),
    }
    for name, data in seeds.items():
        write('fuzz_params', name, data)


def host_parsers():
    z = b'\0'
    seeds = {
        'values': u8(0) + z.join([b'kp', b'28250', b'compensator', b'proposed-sampled', b'31', b'-1e-45',
                                  b'3.4028235e38', b'nan', b'0x10', b'1e400', b'timeout_action', b'fault']),
        'cli_move': u8(1) + z.join([b'--node', b'5', b'move', b'--', b'-0.001', b'--velocity', b'0.05']),
        'cli_set': u8(1) + z.join([b'set', b'kp', b'1e4', b'--lockstep', b'--sync-ticks=70000']),
        'cli_bad': u8(1) + z.join([b'--timeout', b'-1', b'--node=0', b'frobnicate']),
        'numbers': u8(2) + struct.pack('<d', 1e-3) + struct.pack('<d', 1e-6) + frame(cid(NODE, 0x10), u8(1) * 8) +
        frame(cid(NODE, 0x13), u8(8, 5, 0, 16)),
        'numbers_edge': u8(2) + struct.pack('<d', float('inf')) + struct.pack('<d', 0.0) + frame(0, b'', 0) +
        frame(0, b'', 0),
        'sim_file': u8(3) + z.join([b'J = 2.5', b'# comment', b'compensator = proposed-sampled', b'kp 1e4',
                                    b'fs-pos = 14', b'delay-ticks = 1', b'', b'step = 0.002']),
        'sim_file_bad': u8(3) + z.join([b'J = nan', b'velocity-window = 99999999999', b'=', b'unknown = 1']),
        'sim_flags': u8(3) + z.join([b'--J', b'3', b'--fc=9', b'--json', b'--compensator', b'kubo', b'--csv', b'x']),
        'sim_negative_delay': u8(3) + z.join([b'delay-ticks = -1']),
    }
    for name, data in seeds.items():
        write('fuzz_host_parsers', name, data)


def stream():
    def begin(offset, period, timeout, first=0):
        return u8(0, offset, period, timeout) + u16(first)

    def push(seq, pos, vel=None, acc=None, last=False):
        flags = 1 | (0x10 if vel is not None else 0) | (0x20 if acc is not None else 0) | (0x40 if last else 0)
        return u8(flags) + u16(seq) + u16(pos + 32768) + f32(vel or 0.0) + f32(acc or 0.0)

    step = u8(3)
    circle = begin(1, 1, 10) + b''.join(push(i, 10 * i, 10000.0) for i in range(4)) + step * 3
    seeds = {
        'circle_float': u8(0, 0) + circle + b''.join(push(i, 10 * i, 10000.0) + step for i in range(4, 30)),
        'catmull_rom_fixed': u8(1, 0) + begin(2, 3, 5) + b''.join(push(i, i * i) for i in range(6)) + step * 30,
        'gap_then_hold': u8(0, 1) + begin(0, 1, 3) + push(0, 0, 0.0) + push(1, 5, 5000.0) + push(3, 9) + step * 12,
        'overrun': u8(1, 2) + begin(0, 2, 4) + b''.join(push(i, i, 500.0) for i in range(12)) + step * 20,
        'nan_and_abort': u8(0, 0) + begin(0, 1, 2) + push(0, 0, float('nan')) + push(0, 0, 1.0, float('inf')) +
        u8(2) + step * 4 + begin(0, 1, 2) + push(0, 7, 0.0, 0.0, True) + step * 5,
    }
    for name, data in seeds.items():
        write('fuzz_stream', name, data)


if __name__ == '__main__':
    protocol()
    node()
    cia402()
    drive_node()
    error_frame()
    params()
    host_parsers()
    stream()
