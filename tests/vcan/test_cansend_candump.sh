#!/usr/bin/env bash
# A move commanded with cansend and observed with candump (can-utils), axisd in real time: ENABLE (0x021) and MOVE
# (0x024, target 2000 counts = D0 07 00 00) must be acknowledged (ACK 0x035) and STATUS (0x030) must come to show
# at_target (flags bit 1) within one count of 2000. Environment: AXIS_IFACE, AXIS_BIN_DIR (tests/vcan/CMakeLists.txt).
set -uo pipefail
iface=${AXIS_IFACE:?run through ctest}
bin=${AXIS_BIN_DIR:?run through ctest}
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
work=$(mktemp -d)
cleanup() {
  kill "${axisd_pid:-}" "${dump_pid:-}" 2> /dev/null
  wait 2> /dev/null
  rm -rf "$work"
}
trap cleanup EXIT

"$bin/axisd" --iface "$iface" --node 1 --quiet --stats-json "$work/stats.json" &
axisd_pid=$!
candump -L "$iface,030:7FF,035:7FF,033:7FF" > "$work/dump" &
dump_pid=$!
# Wait until axisd sends STATUS (it needs a moment to start, the VM is slow).
for _ in $(seq 100); do grep -q ' 030#' "$work/dump" && break; sleep 0.1; done
grep -q ' 030#' "$work/dump" || fail "no STATUS frame from axisd within 10 s"

cansend "$iface" 021# || fail "cansend ENABLE"
cansend "$iface" 024#D0070000 || fail "cansend MOVE"
# at_target within one count of 2000: STATUS data SS FF GG EE PPPPPPPP (little-endian position).
at_target() {
  local line d flags pos
  while read -r line; do
    d=${line##*#}
    [[ $line == *" 030#"* && ${#d} == 16 && ${d:0:2} == 01 ]] || continue
    flags=$((16#${d:4:2}))
    pos=$((16#${d:14:2}${d:12:2}${d:10:2}${d:8:2}))
    ((pos >= 2147483648)) && pos=$((pos - 4294967296))
    ((flags & 2 && pos >= 1999 && pos <= 2001)) && return 0
  done < "$work/dump"
  return 1
}
for _ in $(seq 300); do at_target && break; sleep 0.1; done
kill "$axisd_pid"
wait "$axisd_pid"
rc=$?
axisd_pid=
sleep 0.2
grep -q ' 035#01$' "$work/dump" || fail "no ACK of ENABLE (035#01) in: $(grep -v ' 030#' "$work/dump" | head)"
grep -q ' 035#04$' "$work/dump" || fail "no ACK of MOVE (035#04)"
at_target || fail "STATUS never showed enabled and at_target at 2000 +- 1 counts; last: $(grep ' 030#' "$work/dump" | tail -3)"
((rc == 0)) || fail "axisd exited with $rc on SIGTERM"
echo "ok: cansend move, candump saw: $(grep ' 030#' "$work/dump" | tail -1)"
echo "axisd: $(cat "$work/stats.json")"
