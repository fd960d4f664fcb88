#!/usr/bin/env bash
# Integration, the live offline-tuning path: lcm-logplayer plays a flight log's STATE_ESTIMATE
# channel into a running pcvpc_controller (its own process, udpm inside a private network
# namespace), and lcm-logger records the controller's fresh MPC_PLAN/REFERENCE outputs.
# The controller runs with --clock message: the log's timestamps are old, and on the wall clock
# every estimate would be dropped as more than 1 s from the receiver's clock.
set -euo pipefail
ROOT=$1
BIN=$2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$BIN/bin/pcvpc_lockstep" gate_reach_3 --out "$TMP/flight" --log >/dev/null 2>&1 || true
test -s "$TMP/flight/flight.lcmlog"
"$BIN/bin/pcvpc_mission_config" --scenario gate_reach_3 --base "$ROOT/config/controller.yaml" \
  --out "$TMP/controller.yaml" >/dev/null
cat > "$TMP/run.sh" <<SH
set -e
ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
URL='udpm://239.255.76.77:7677?ttl=0'
"$BIN/bin/pcvpc_controller" --lcm-url "\$URL" --clock message --config "$TMP/controller.yaml" 2>"$TMP/controller.err" &
ctl=\$!
lcm-logger --lcm-url="\$URL" --channel='MPC_PLAN|REFERENCE|CONTROL' "$TMP/live.lcmlog" >/dev/null 2>&1 &
lg=\$!
sleep 1
lcm-logplayer --lcm-url="\$URL" --regexp='^STATE_ESTIMATE\$' --speed=4 "$TMP/flight/flight.lcmlog"
sleep 1
kill -INT \$lg; kill -TERM \$ctl; wait \$lg || true; wait \$ctl
SH
unshare -n bash "$TMP/run.sh"
plans=$("$BIN/bin/pcvpc_logdump" "$TMP/live.lcmlog" --channel MPC_PLAN | wc -l)
recorded=$("$BIN/bin/pcvpc_logdump" "$TMP/flight/flight.lcmlog" --channel MPC_PLAN | wc -l)
echo "live plans $plans (recorded flight: $recorded)"
# Every replayed estimate that passes the rate limit gives a plan; allow for UDP loss/timing.
[[ $plans -ge $((recorded / 2)) ]] || { echo "too few live plans"; cat "$TMP/controller.err"; exit 1; }
echo "live replay passed"
