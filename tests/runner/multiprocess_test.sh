#!/usr/bin/env bash
# Integration, real time, multi-process, inside a private network namespace (fly.sh --isolated):
#   flight  — pcvpc_procman launches sim, perception, estimator, controller, the loggers and the
#             stall probe; a 10 s gate reach from (-2, 0, 3) succeeds; the log holds every channel
#             at plausible rates;
#             SIM_TRUTH travelled on a separate LCM URL that only the truth logger heard (it is not
#             in flight.lcmlog), so the flight succeeded without any position information; the
#             controller's replay of the log pairs its plans with the recorded ones.
#   hard_start — a 10 s real-time gate reach from Table I start 1 (-2, 6, 3), heading -30 deg,
#             succeeds.
#   kill_perception, kill_estimator, kill_controller — during the default mission's 3-pass form
#             (quarter circle at 8 m/s) the node is killed with SIGKILL in the second pass;
#             procman respawns it (auto_respawn, 0.1 s back-off); no other process restarts, the
#             sim finishes, and the flight succeeds judged as the fault campaign judges a restart
#             (outside [kill, the respawned node's first output + 1 s], pcvpc_flight_report --kill).
#   malformed — the bus test: during the default mission (quarter circle at 8 m/s) a publisher
#             in the same namespace sends malformed messages (length-lying, truncated, bit-flipped
#             after a valid fingerprint) on every flight channel at 800 messages/s; the flight
#             succeeds, no process restarts, and every node's NODE_HEALTH counts what it dropped.
set -euo pipefail
ROOT=$1
BIN=$2
MODE=$3
TMP=$(mktemp -d)
trap '[[ -n ${PCVPC_KEEP_TMP:-} ]] || rm -rf "$TMP"' EXIT
export PCVPC_BUILD_DIR=$BIN PCVPC_RUN_DIR=$TMP/run

source "$ROOT/tests/runner/flight_checks.sh"
json_num() { grep -o "\"$1\": [-0-9.e+]*" "$2" | head -1 | awk '{print $2}'; }

case $MODE in
  flight)
    "$ROOT/tools/fly.sh" gate_reach_3 --isolated --duration 10 --no-plots >"$TMP/fly.txt" 2>&1 || true
    cat "$TMP/fly.txt" | tail -12
    test -s "$TMP/run/summary.json" || { echo "no summary.json"; exit 1; }
    [[ $(json_bool success "$TMP/run/summary.json") == true ]] || { echo "gate reach failed"; exit 1; }
    # The stall probe ran next to the flight and the latency benchmark read its record.
    head -1 "$TMP/run/stalls.csv" | grep -qx 'start_utime,duration_ms,cpu' || { echo "no stalls.csv"; exit 1; }
    "$BIN/bin/pcvpc_bench" latency --log "$TMP/run/flight.lcmlog" > "$TMP/lat.txt"
    tail -1 "$TMP/lat.txt"
    tail -1 "$TMP/lat.txt" | grep -q '"latency_p99_ms_no_stall"' || { echo "latency bench ignored stalls.csv"; exit 1; }
    last=$(tail -1 "$TMP/lat.txt")
    rate() { echo "$last" | grep -o "\"rate_hz_$1\": [0-9.e+]*" | awk '{print $2}'; }
    check() {  # channel min max
      local r; r=$(rate "$1")
      [[ -n $r ]] || { echo "channel $1 missing from the log"; exit 1; }
      awk -v r="$r" -v lo="$2" -v hi="$3" 'BEGIN { exit !(r >= lo && r <= hi) }' \
        || { echo "channel $1 at $r Hz, expected [$2, $3]"; exit 1; }
    }
    check IMU 180 220
    check VELOCITY 45 55
    check HEADING 45 55
    check CAMERA 27 33
    check TAG 27 33
    check STATE_ESTIMATE 90 140
    # MPC_PLAN: a solve per estimate (max_solve_rate_hz 100: the 100 Hz stream, plus the
    # estimates published on a fused detection). CONTROL: the 20 Hz playback, each solve's first
    # input and, on the stamp schedule, before arming an IDLE command per estimate.
    check CONTROL 18 160
    check MPC_PLAN 10 140
    check SIM_STATUS 8 12
    if "$BIN/bin/pcvpc_logdump" "$TMP/run/flight.lcmlog" --channel SIM_TRUTH --max 1 | grep -q SIM_TRUTH; then
      echo "SIM_TRUTH reached the flight bus"; exit 1
    fi
    "$BIN/bin/pcvpc_logdump" "$TMP/run/truth.lcmlog" --channel SIM_TRUTH --max 1 | grep -q SIM_TRUTH \
      || { echo "truth logger heard no SIM_TRUTH"; exit 1; }
    # Offline replay of the real-time log pairs (nearly) every replayed plan with a recorded one
    # of the same estimate (wall-clock plan starts cannot be matched exactly).
    "$BIN/bin/pcvpc_replay" --log "$TMP/run/flight.lcmlog" --node controller --out "$TMP/replay" >"$TMP/replay.txt"
    tail -1 "$TMP/replay.txt"
    solves=$(grep -o 'solves [0-9]*' "$TMP/replay.txt" | awk '{print $2}')
    matched=$(grep -o 'matched to recorded [0-9]*' "$TMP/replay.txt" | awk '{print $4}')
    awk -v s="$solves" -v m="$matched" 'BEGIN { exit !(s > 100 && m >= 0.9 * s) }' \
      || { echo "replay matched $matched of $solves plans to the recording"; exit 1; }
    # The same start on the lockstep runner: both succeed, final errors within 0.3 m of each other.
    "$BIN/bin/pcvpc_lockstep" gate_reach_3 --out "$TMP/lockstep" >/dev/null 2>&1 || true
    [[ $(json_bool success "$TMP/lockstep/summary.json") == true ]] || { echo "lockstep gate reach failed"; exit 1; }
    rt=$(json_num final_position_error_m "$TMP/run/summary.json")
    ls=$(json_num final_position_error_m "$TMP/lockstep/summary.json")
    echo "final position error: real time $rt m, lockstep $ls m"
    awk -v a="$rt" -v b="$ls" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.3) }' \
      || { echo "real-time and lockstep final errors differ by more than 0.3 m"; exit 1; }
    echo "multi-process flight passed"
    ;;
  hard_start)
    # The hardest Table I start in real time (8 m out, heading -30 deg, tag near the image edge):
    # lockstep results alone missed a controller change that crashed it (docs/results.md).
    "$ROOT/tools/fly.sh" gate_reach_1 --isolated --duration 10 --no-plots >"$TMP/fly.txt" 2>&1 || true
    tail -10 "$TMP/fly.txt"
    test -s "$TMP/run/summary.json" || { echo "no summary.json"; exit 1; }
    [[ $(json_bool success "$TMP/run/summary.json") == true ]] || { echo "gate reach from start 1 failed"; exit 1; }
    echo "real-time gate reach from Table I start 1 passed"
    ;;
  kill_perception|kill_estimator|kill_controller)
    node=${MODE#kill_}
    # The sim starts ~3 s after fly.sh, the mission ~1.7 s later, a pass takes 2.65 s: 8.5 s is in
    # the second pass.
    ( sleep 8.5; date +%s%6N >"$TMP/kill_utime"; pkill -KILL -f "$BIN/bin/pcvpc_$node( |$)" || true ) &
    killer=$!
    "$ROOT/tools/fly.sh" quarter_circle --speed 8 --passes 3 --isolated --no-plots >"$TMP/fly.txt" 2>&1 || true
    wait $killer || true
    tail -12 "$TMP/fly.txt"
    test -s "$TMP/kill_utime" || { echo "the kill did not happen"; exit 1; }
    stats=$TMP/run/process_stats.json
    test -s "$stats" || { echo "no process stats"; exit 1; }
    [[ $(restarts "$stats" "$node") -ge 1 ]] || { echo "$node was not respawned"; exit 1; }
    for n in sim perception estimator controller; do
      [[ $n == "$node" ]] || [[ $(restarts "$stats" $n) -eq 0 ]] || { echo "$n restarted too"; exit 1; }
    done
    "$BIN/bin/pcvpc_flight_report" --log "$TMP/run/flight.lcmlog" --truth-log "$TMP/run/truth.lcmlog" \
      --scenario "$TMP/run/config/scenario.yaml" --kill "$node@$(cat "$TMP/kill_utime")" \
      --out "$TMP/judged" --no-plots >"$TMP/judged.txt"
    head -4 "$TMP/judged.txt"
    grep -o '"fault_window_s": \[[^]]*\]' "$TMP/judged/summary.json"
    sim_state=$(grep -o '"sim_state": "[a-z]*"' "$TMP/judged/summary.json" | awk -F'"' '{print $4}')
    [[ $sim_state == finished ]] || { echo "sim ended '$sim_state'"; exit 1; }
    [[ $(json_bool success "$TMP/judged/summary.json") == true ]] || { echo "flight with a $node restart failed"; exit 1; }
    echo "kill -9 of $node in the second pass: respawned, flight succeeded outside the fault window"
    ;;
  malformed)
    url='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608'
    cat > "$TMP/bus.sh" <<SH
set -e
ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
# The fuzzer is a misbehaving process of this flight: its messages carry the flight's id.
export PCVPC_FLIGHT_ID=7700123
# From the nodes' start (the sim starts 2.5 s later) until the flight has ended.
( sleep 0.6; exec "$BIN/tests/pcvpc_bus_fuzzer" --lcm-url '$url' --rate 800 --duration 120 >"$TMP/bus.txt" ) &
fuzzer=\$!
PCVPC_IN_NETNS=1 "$ROOT/tools/fly.sh" quarter_circle --speed 8 --isolated --lcm-url '$url' --no-plots >"$TMP/fly.txt" 2>&1 || true
kill -TERM \$fuzzer; wait \$fuzzer || true
SH
    unshare -n bash "$TMP/bus.sh"
    tail -8 "$TMP/fly.txt"
    cat "$TMP/bus.txt"
    test -s "$TMP/run/summary.json" || { echo "no summary.json"; exit 1; }
    [[ $(json_bool success "$TMP/run/summary.json") == true ]] || { echo "flight under malformed traffic failed"; exit 1; }
    rate=$(grep -o 'messages in [0-9.]* s ([0-9.]*' "$TMP/bus.txt" | awk -F'(' '{print $2}')
    awk -v r="$rate" 'BEGIN { exit !(r >= 500) }' || { echo "malformed traffic only $rate /s"; exit 1; }
    stats=$TMP/run/process_stats.json
    for n in perception estimator controller; do
      [[ $(restarts "$stats" $n) -eq 0 ]] || { echo "$n restarted under malformed traffic"; exit 1; }
    done
    # Each node's last NODE_HEALTH: the malformed messages counted under a wire or plausibility
    # reason, no handler exception. (The fuzzer's own NODE_HEALTH mutants carry the node name
    # "bus_fuzzer", which no bit flip turns into a real node's.)
    "$BIN/bin/pcvpc_logdump" "$TMP/run/flight.lcmlog" --channel NODE_HEALTH >"$TMP/health.txt" 2>/dev/null
    for n in sim perception estimator controller; do
      last=$(grep " node=$n " "$TMP/health.txt" | tail -1)
      [[ -n $last ]] || { echo "no NODE_HEALTH from $n"; exit 1; }
      echo "$last"
      field() { echo "$last" | grep -o " $1=[0-9]*" | cut -d= -f2; }
      wire=$(( $(field dropped_decode) + $(field dropped_length) + $(field dropped_size) + $(field dropped_nonfinite) + $(field dropped_clock) ))
      ((wire > 0)) || { echo "$n counted no malformed message"; exit 1; }
      (( $(field handler_errors) == 0 )) || { echo "$n caught handler exceptions"; exit 1; }
    done
    echo "malformed traffic: flight succeeded, no restarts, every node counted its drops"
    ;;
esac
