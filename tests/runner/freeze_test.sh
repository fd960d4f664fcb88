#!/usr/bin/env bash
# Integration, real time, multi-process (fly.sh --isolated): a flight node frozen with SIGSTOP in
# the second pass of the default mission's 3-pass form (quarter circle at 8 m/s). A stopped
# process is alive to procman, which never respawns it: what stops the vehicle is what is left.
#   controller — the autopilot's CONTROL timeout: it brakes on the estimator's velocity
#             (STATE_ESTIMATE, still fresh), hovers, descends and lands;
#   estimator — the controller sees its estimate go stale and says MODE_FAILSAFE; the autopilot
#             brakes on its own velocity sensor (an optical-flow sensor on PX4) and lands;
#   estimator_no_velocity_sensor — the same with that sensor not reporting to the autopilot: with
#             no velocity source left it levels and lands; how far it coasts is reported, not
#             bounded.
# Judged on the true state by pcvpc_stop_report (runner::StopMonitor, as the lockstep stop tests
# and the fault campaign): the drift from the failsafe entry to the touchdown within
# v²/(2 · 3 m/s²) + 1 m of the true horizontal speed v at entry, a touchdown at ≤ 0.3 m/s
# horizontal and ≤ 0.8 m/s vertical, tilt below 60°, no altitude under 0.3 m before the landing.
set -euo pipefail
ROOT=$1
BIN=$2
MODE=$3
TMP=$(mktemp -d)
trap '[[ -n ${PCVPC_KEEP_TMP:-} ]] || rm -rf "$TMP"' EXIT
export PCVPC_BUILD_DIR=$BIN PCVPC_RUN_DIR=$TMP/run

case $MODE in
  controller) node=controller; sim_config=$ROOT/config/sim.yaml ;;
  estimator) node=estimator; sim_config=$ROOT/config/sim.yaml ;;
  estimator_no_velocity_sensor)
    node=estimator
    sim_config=$TMP/sim.yaml
    sed 's/^\( *velocity_sensor_to_autopilot:\) *true/\1 false/' "$ROOT/config/sim.yaml" >"$sim_config"
    grep -q 'velocity_sensor_to_autopilot: false' "$sim_config" \
      || { echo "could not switch the autopilot's velocity sensor off"; exit 1; } ;;
  *) echo "freeze_test: unknown mode $MODE" >&2; exit 2 ;;
esac

# The sim starts ~3 s after fly.sh, the mission ~1.7 s later, a pass takes 2.65 s: 8.5 s is in
# the second pass. The process stays stopped until the vehicle has landed (braking, 2 s hover, a
# 3 m descent at 0.5 m/s), then is continued so that procman can stop it.
(
  sleep 8.5
  pkill -STOP -f "$BIN/bin/pcvpc_$node( |$)" || true
  date +%s%6N >"$TMP/stop_utime"
  sleep 16
  pkill -CONT -f "$BIN/bin/pcvpc_$node( |$)" || true
) &
freezer=$!
"$ROOT/tools/fly.sh" quarter_circle --speed 8 --passes 3 --duration 30 --isolated --no-plots \
  --sim-config "$sim_config" >"$TMP/fly.txt" 2>&1 || true
wait $freezer || true
tail -6 "$TMP/fly.txt"
test -s "$TMP/stop_utime" || { echo "the SIGSTOP did not happen"; exit 1; }
stats=$TMP/run/process_stats.json
test -s "$stats" || { echo "no process stats"; exit 1; }
source "$ROOT/tests/runner/flight_checks.sh"
for n in sim perception estimator controller; do
  [[ $(restarts "$stats" $n) -eq 0 ]] || { echo "$n restarted (a stopped process is alive)"; exit 1; }
done

report=$("$BIN/bin/pcvpc_stop_report" --log "$TMP/run/flight.lcmlog" --truth-log "$TMP/run/truth.lcmlog") \
  || { echo "no failsafe after $node was stopped: $report"; exit 1; }
echo "stop: $report"
num() { echo "$report" | grep -o "\"$1\": [-0-9.e+]*" | awk '{print $2}'; }
str() { echo "$report" | grep -o "\"$1\": [a-z\"][^,}]*" | awk -F': ' '{print $2}' | tr -d '"'; }
[[ $(str touched_down) == true ]] || { echo "no touchdown"; exit 1; }
[[ $(str resumed) == false ]] || { echo "the mission resumed with $node stopped"; exit 1; }
check() {  # description awk-condition
  awk -v d="$(num drift_m)" -v b="$(num braking_bound_m)" -v h="$(num touchdown_horizontal_mps)" \
      -v v="$(num touchdown_vertical_mps)" -v t="$(num max_tilt_after_entry_deg)" \
      -v z="$(num min_altitude_before_landing_m)" "BEGIN { exit !($2) }" \
    || { echo "$1 ($report)"; exit 1; }
}
check "tilt 60 deg or more" "t < 60"
check "vertical touchdown above 0.8 m/s" "v <= 0.8"
check "below 0.3 m before the landing" "z >= 0.3"
case $MODE in
  controller)
    [[ $(str entry_by) == "autopilot timeout" ]] || { echo "entered by '$(str entry_by)'"; exit 1; }
    check "drift past the braking bound" "d <= b"
    check "horizontal touchdown above 0.3 m/s" "h <= 0.3" ;;
  estimator)
    [[ $(str entry_by) == "controller failsafe" ]] || { echo "entered by '$(str entry_by)'"; exit 1; }
    check "drift past the braking bound" "d <= b"
    check "horizontal touchdown above 0.3 m/s" "h <= 0.3" ;;
  estimator_no_velocity_sensor)
    [[ $(str entry_by) == "controller failsafe" ]] || { echo "entered by '$(str entry_by)'"; exit 1; }
    echo "no velocity source: levelled and landed $(num drift_m) m from the entry" \
      "($(num entry_speed_mps) m/s there), touchdown $(num touchdown_horizontal_mps) m/s horizontal" ;;
esac
if [[ $MODE == estimator_no_velocity_sensor ]]; then
  echo "$node stopped (SIGSTOP) in the second pass, no velocity sensor: the vehicle levelled and landed"
else
  echo "$node stopped (SIGSTOP) in the second pass: the vehicle stopped within the braking bound and landed"
fi
