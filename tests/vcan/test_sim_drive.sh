#!/usr/bin/env bash
# sim-drive on vcan, by cansend and candump (can-utils): the boot-up message (705#00), an expedited SDO read of
# 0x1000 (585#43 00 10 00 92 01 02 00) and a write of 0x1017 (585#60 ...), an abort for an unknown object
# (0x06020000), NMT start and the operational heartbeat (705#05), a SYNC answered by the default TPDO2 (statusword
# 0x0240 + position 0), the stdin commands `sdo silent` (no answer), `fault 0x2310` (EMCY 085#1023 03 ...), `status`
# and `quit` (exit status 0, --stats-json written), node 5 in real time; then node 6 in lock-step with
# --fault-after-syncs and --log. Environment: AXIS_IFACE, AXIS_BIN_DIR (tests/vcan/CMakeLists.txt).
set -uo pipefail
iface=${AXIS_IFACE:?run through ctest}
bin=${AXIS_BIN_DIR:?run through ctest}
fail() {
  echo "FAIL: $*" >&2
  echo "candump:" >&2
  cat "$work/dump" >&2
  echo "sim-drive stdout:" >&2
  cat "$work/out" >&2
  exit 1
}
work=$(mktemp -d)
cleanup() {
  exec 3>&- 2> /dev/null
  kill "${drive_pid:-}" "${dump_pid:-}" "${dump6_pid:-}" 2> /dev/null
  wait 2> /dev/null
  rm -rf "$work"
}
trap cleanup EXIT

# Waits up to 10 s for a line matching the extended regex $1 in file $2.
wait_for() {
  for _ in $(seq 100); do
    grep -Eq "$1" "$2" && return 0
    sleep 0.1
  done
  return 1
}

candump -L "$iface,705:7FF,585:7FF,085:7FF,185:7FF,285:7FF" > "$work/dump" &
dump_pid=$!
sleep 0.3
mkfifo "$work/in"
"$bin/sim-drive" --iface "$iface" --node 5 --quiet --stats-json "$work/stats.json" < "$work/in" > "$work/out" &
drive_pid=$!
exec 3> "$work/in"

wait_for ' 705#00$' "$work/dump" || fail "no boot-up message 705#00 within 10 s"

cansend "$iface" 605#4000100000000000 || fail "cansend SDO upload"
wait_for ' 585#4300100092010200$' "$work/dump" || fail "no SDO answer 0x1000 = 0x00020192"
cansend "$iface" 605#4000200000000000 || fail "cansend SDO upload of 0x2000"
wait_for ' 585#8000200000000206$' "$work/dump" || fail "no abort 0x06020000 for 0x2000"
cansend "$iface" 605#2B17100032000000 || fail "cansend SDO download 0x1017 = 50"
wait_for ' 585#6017100000000000$' "$work/dump" || fail "no download response for 0x1017"
wait_for ' 705#7F$' "$work/dump" || fail "no pre-operational heartbeat 705#7F"

cansend "$iface" 000#0105 || fail "cansend NMT start"
wait_for ' 705#05$' "$work/dump" || fail "no operational heartbeat 705#05"
cansend "$iface" 080# || fail "cansend SYNC"
wait_for ' 285#400200000000$' "$work/dump" || fail "no TPDO2 (statusword 0x0240, position 0) after SYNC"

echo "sdo silent" >&3
wait_for '^ok sdo silent$' "$work/out" || fail "no reply to 'sdo silent'"
before=$(grep -c ' 585#' "$work/dump")
cansend "$iface" 605#4000100000000000
sleep 0.5
after=$(grep -c ' 585#' "$work/dump")
((after == before)) || fail "an SDO answer while silent"
echo "sdo normal" >&3
echo "fault 0x2310" >&3
wait_for ' 085#1023030000000000$' "$work/dump" || fail "no EMCY 0x2310 with error register 0x03"
echo "status" >&3
wait_for '^status nmt=operational state=fault statusword=0x0208 ' "$work/out" || fail "status does not show the fault"
echo "quit" >&3
for _ in $(seq 50); do kill -0 "$drive_pid" 2> /dev/null || break; sleep 0.1; done
wait "$drive_pid"
rc=$?
drive_pid=
((rc == 0)) || fail "sim-drive exited with $rc after quit"
grep -q '"syncs": 1,' "$work/stats.json" || fail "stats: $(cat "$work/stats.json")"
grep -q '"emcy": 1,' "$work/stats.json" || fail "stats: $(cat "$work/stats.json")"

# Lock-step with a fault from the command line: node 6 faults after its 2nd SYNC (EMCY 0x7500, error register 0x01), so
# the TPDO2 of the 3rd SYNC shows statusword 0x0208; the --log CSV has one line per SYNC.
candump -L "$iface,706:7FF,086:7FF,286:7FF" > "$work/dump6" &
dump6_pid=$!
sleep 0.3
"$bin/sim-drive" --iface "$iface" --node 6 --lockstep --quiet --fault-after-syncs 2 --fault-code 0x7500 \
  --log "$work/log.csv" < /dev/null &
drive_pid=$!
wait_for ' 706#00$' "$work/dump6" || fail "lock-step: no boot-up message 706#00"
cansend "$iface" 000#0106 || fail "cansend NMT start node 6"
sleep 0.2
for _ in 1 2 3; do
  cansend "$iface" 080# || fail "cansend SYNC"
  sleep 0.05
done
wait_for ' 086#0075010000000000$' "$work/dump6" || fail "lock-step: no EMCY 0x7500 after the 2nd SYNC: $(cat "$work/dump6")"
wait_for ' 286#080200000000$' "$work/dump6" || fail "lock-step: the 3rd TPDO2 does not show the fault: $(cat "$work/dump6")"
(($(grep -c ' 286#' "$work/dump6") == 3)) || fail "lock-step: not one TPDO2 per SYNC: $(cat "$work/dump6")"
kill "$drive_pid"
wait "$drive_pid"
rc=$?
drive_pid=
kill "$dump6_pid" 2> /dev/null
((rc == 0)) || fail "sim-drive --lockstep exited with $rc on SIGTERM"
[[ $(head -1 "$work/log.csv") == "sync,position_counts,velocity_counts_per_s,applied_force_N,statusword" ]] ||
  fail "log header: $(head -1 "$work/log.csv")"
[[ $(sed -n 4p "$work/log.csv") == "3,0,0,0,520" ]] || fail "log line of SYNC 3: $(cat "$work/log.csv")"

# Exit status 4 and the interface error text for an interface that does not exist.
"$bin/sim-drive" --iface nosuchcan0 --quiet 2> "$work/err" < /dev/null
rc=$?
((rc == 4)) || fail "sim-drive on a missing interface exited with $rc, not 4"
grep -q "no network interface named 'nosuchcan0'" "$work/err" || fail "error text: $(cat "$work/err")"

echo "ok: sim-drive booted, answered SDOs, heartbeats, a TPDO per SYNC, stdin fault injection, lock-step with --fault-after-syncs and --log"
echo "sim-drive: $(tr -d '\n' < "$work/stats.json")"
