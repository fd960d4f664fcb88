#!/usr/bin/env bash
# Integration, real time, a flight split over two "hosts": two network namespaces joined only to
# each other by a veth pair (private addresses, multicast routed over the pair with TTL 1 — the
# one exception to TTL 0: nothing else is reachable from either namespace). One pcvpc_procman per
# namespace runs procman/pcvpc_two_hosts.pmd with --host: vehicle (perception, estimator, flight
# logger) and ground (sim, controller, truth logger, SIM_TRUTH on TTL 0 so it never crosses). The
# default mission (quarter circle at 8 m/s) must succeed, and pcvpc_bench latency reports the image
# → CONTROL latency across the link.
set -euo pipefail
ROOT=$1
BIN=$2
TMP=$(mktemp -d)
V=pcvpc_vehicle_$$
G=pcvpc_ground_$$
cleanup() {
  ip netns del "$V" 2>/dev/null || true
  ip netns del "$G" 2>/dev/null || true
  [[ -n ${PCVPC_KEEP_TMP:-} ]] || rm -rf "$TMP"
}
trap cleanup EXIT
ip netns add "$V"
ip netns add "$G"
ip link add veth-v netns "$V" type veth peer name veth-g netns "$G"
for ns in "$V:veth-v:10.231.7.1" "$G:veth-g:10.231.7.2"; do
  IFS=: read -r n dev addr <<<"$ns"
  ip -n "$n" link set lo up
  ip -n "$n" addr add "$addr/30" dev "$dev"
  ip -n "$n" link set "$dev" up
  ip -n "$n" route add 224.0.0.0/4 dev "$dev"
done

url='udpm://239.255.76.67:7667?ttl=1&recv_buf_size=8388608'
truth_url='udpm://239.255.76.68:7668?ttl=0'
run=$TMP/run
mkdir -p "$run/config"
cp "$ROOT"/config/{sim,perception,estimator}.yaml "$run/config/"
"$BIN/bin/pcvpc_mission_config" --scenario quarter_circle --speed 0 --passes 0 --duration 0 \
  --base "$ROOT/config/controller.yaml" --out "$run/config/controller.yaml" \
  --scenario-out "$run/config/scenario.yaml" >/dev/null
export PCVPC_BIN=$BIN/bin PCVPC_CONFIG=$run/config PCVPC_RUN_DIR=$run LCM_URL=$url \
  TRUTH_LCM_URL=$truth_url SCENARIO=$run/config/scenario.yaml SPEED=0 PASSES=0 DURATION=0
# One flight over both launchers: the same flight id on both sides of the link.
export PCVPC_FLIGHT_ID=$(($(od -An -N8 -td8 /dev/urandom) & 0x7fffffffffffffff | 1))
pmd=$ROOT/procman/pcvpc_two_hosts.pmd
ip netns exec "$V" "$BIN/bin/pcvpc_procman" "$pmd" --host vehicle --script fly_vehicle \
  --on-script-complete observe --log-dir "$run/logs_vehicle" --no-tty --status-period 0 \
  --stats "$run/vehicle_stats.json" >"$TMP/vehicle.txt" 2>&1 &
vehicle=$!
sleep 2
ip netns exec "$G" "$BIN/bin/pcvpc_procman" "$pmd" --host ground --script fly_ground \
  --log-dir "$run/logs_ground" --no-tty --status-period 0 --timeout 60 \
  --stats "$run/ground_stats.json" >"$TMP/ground.txt" 2>&1 || { tail -20 "$TMP/ground.txt"; exit 1; }
kill -INT "$vehicle"
wait "$vehicle" || true
tail -3 "$TMP/vehicle.txt"
tail -3 "$TMP/ground.txt"
"$BIN/bin/pcvpc_flight_report" --log "$run/flight.lcmlog" --truth-log "$run/truth.lcmlog" \
  --scenario "$run/config/scenario.yaml" --out "$run/report" --no-plots >"$TMP/report.txt"
head -4 "$TMP/report.txt"
grep -q '"success": true' "$run/report/summary.json" || { echo "split flight failed"; exit 1; }
# SIM_TRUTH stayed on the ground (TTL 0): the vehicle's flight log has none.
if "$BIN/bin/pcvpc_logdump" "$run/flight.lcmlog" --channel SIM_TRUTH --max 1 | grep -q SIM_TRUTH; then
  echo "SIM_TRUTH crossed the link"; exit 1
fi
"$BIN/bin/pcvpc_bench" latency --log "$run/flight.lcmlog" | tail -1
echo "two-host flight: succeeded with perception and estimator in one namespace, sim and controller in the other"
