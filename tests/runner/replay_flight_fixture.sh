#!/usr/bin/env bash
# Fixture of the live-replay tests: a short real-time flight of the default mission (quarter circle
# at 8 m/s, 5 s) through ./pcvpc fly --isolated (private network namespace), recorded to
# OUT/flight.lcmlog with the configs it flew (OUT/config/). The flight must succeed.
set -euo pipefail
ROOT=$1
BIN=$2
OUT=$3
rm -rf "$OUT"
export PCVPC_BUILD_DIR=$BIN PCVPC_RUN_DIR=$OUT
"$ROOT/tools/fly.sh" quarter_circle --isolated --duration 5 --no-plots >"$OUT.fly.txt" 2>&1 || true
tail -3 "$OUT.fly.txt"
test -s "$OUT/flight.lcmlog" || { echo "no flight.lcmlog"; cat "$OUT.fly.txt"; exit 1; }
grep -q '"success": true' "$OUT/summary.json" || { echo "the recorded flight failed"; exit 1; }
# A flight refuses the message clock: its nodes must time out when their inputs stop.
rc=0
"$ROOT/tools/fly.sh" --clock message >"$OUT.clock.txt" 2>&1 || rc=$?
[[ $rc -eq 2 ]] && grep -q 'monotonic clock' "$OUT.clock.txt" \
  || { echo "fly --clock message: exit $rc"; cat "$OUT.clock.txt"; exit 1; }
echo "recorded flight in $OUT"
