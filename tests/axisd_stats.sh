#!/usr/bin/env bash
# axisd reports its loop's statistics while it runs (SIGUSR1) and at exit (--stats-json), with the real-time
# figures docs/protocol.md names. No CAN needed: --iface none, the simulated plant in process.
# usage: axisd_stats.sh AXISD
set -euo pipefail
axisd=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$axisd" --iface none --no-rt --quiet --duration 3 --stats-json "$dir/s.json" &
pid=$!
sleep 1.5
kill -USR1 "$pid"
sleep 0.5
[ -s "$dir/s.json" ] || { echo "FAIL: no statistics after SIGUSR1"; exit 1; }
mid=$(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["ticks"])' "$dir/s.json")
wait "$pid"
/usr/bin/python3 - "$dir/s.json" "$mid" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
mid = int(sys.argv[2])
for k in ("ticks", "overruns", "mean_lateness_us", "p99_lateness_us", "max_lateness_us", "late_ticks", "drive"):
    if k not in d:
        sys.exit(f"FAIL: {k} missing from the statistics")
if not 500 <= mid < d["ticks"]:
    sys.exit(f"FAIL: the SIGUSR1 report had {mid} ticks, the final one {d['ticks']}")
if d["drive"]["kind"] != "sim" or not d["max_lateness_us"] >= d["p99_lateness_us"] >= 0:
    sys.exit(f"FAIL: implausible statistics {d}")
print(f"ok: {mid} ticks at SIGUSR1, {d['ticks']} at exit; lateness mean {d['mean_lateness_us']} us, "
      f"p99 {d['p99_lateness_us']} us, max {d['max_lateness_us']} us, {d['overruns']} overruns")
PY
