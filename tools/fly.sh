#!/usr/bin/env bash
# ./pcvpc fly [SCENARIO] [--speed V] [--passes N] [--duration S] [--isolated] [--lcm-url URL] [--no-plots]
#             [--clock monotonic] (the only clock a flight runs on; --clock message is refused)
#             [--schedule stamp|arrival] (stamp, default: estimates and plans timed by the inputs'
#             stamps, so a replay of the flight's sensor channels computes its commands; arrival:
#             by their arrival, the lockstep experiments' rules)
# Real-time flight of the whole stack over LCM udpm through pcvpc_procman (procman/pcvpc.pmd,
# script "fly"). SCENARIO is a name of config/scenarios/ (default quarter_circle: the paper's
# quarter circle at 8 m/s) or a scenario YAML file; --speed/--passes/--duration override its own.
# The scenario as flown and the controller and perception params derived from it go to runs/<timestamp>/config/. Every flight channel is recorded by lcm-logger to runs/<timestamp>/flight.lcmlog;
# SIM_TRUTH goes on a separate LCM URL that only the truth logger hears (truth.lcmlog), so no
# flight node could read it. At the scenario's end: summary.json and PNG plots next to the logs.
set -euo pipefail
ROOT=$(cd "$(dirname "$(readlink -f "$0")")/.." && pwd)
BUILD=${PCVPC_BUILD_DIR:-$ROOT/build}
BIN=$BUILD/bin

scenario=quarter_circle
speed=0      # 0: the scenario's own
passes=0
duration=0
isolated=0
url=""
plots=()
schedule=stamp
while (($#)); do
  case $1 in
    --speed) speed=$2; shift 2 ;;
    --passes) passes=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --isolated) isolated=1; shift ;;
    --lcm-url) url=$2; shift 2 ;;
    --no-plots) plots+=(--no-plots); shift ;;
    --schedule)
      [[ ${2:-} == stamp || ${2:-} == arrival ]] \
        || { echo "fly: --schedule takes stamp or arrival" >&2; exit 2; }
      schedule=$2; shift 2 ;;
    --clock|--clock=*)
      clock=${1#--clock}; clock=${clock#=}
      if [[ $1 == --clock ]]; then
        (($# >= 2)) || { echo "fly: --clock needs a value" >&2; exit 2; }
        clock=$2; shift
      fi
      shift
      # A flight's nodes must time out when their inputs stop; on the message clock (now = the
      # newest input's utime) a node whose inputs stop never sees time pass, so no failsafe trips.
      if [[ $clock != monotonic ]]; then
        echo "fly: --clock $clock is for replaying a log into live nodes (lcm-logplayer, see README" \
          "\"The tuning loop\"); a flight runs its nodes on the monotonic clock, where a node whose" \
          "inputs stop times out" >&2
        exit 2
      fi
      ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fly: unknown option $1" >&2; exit 2 ;;
    *) scenario=$1; shift ;;
  esac
done
# TTL 0: nothing leaves the host. CAMERA frames are 300 kB: give receivers a large UDP buffer.
url=${url:-${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608}}
truth_url=${TRUTH_LCM_URL:-udpm://239.255.76.68:7668?ttl=0}

if ((isolated)) && [[ -z ${PCVPC_IN_NETNS:-} ]]; then
  # Private network namespace: loopback only, multicast routed to lo. Nothing can leave it.
  exec unshare -n env PCVPC_IN_NETNS=1 bash -c \
    'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$0" "$@"' \
    "$0" "$scenario" --speed "$speed" --passes "$passes" --duration "$duration" --lcm-url "$url" --schedule "$schedule" "${plots[@]}"
fi

if ! "$BIN/pcvpc_lcm_selftest" --lcm-url "$url" >/dev/null 2>&1; then
  cat >&2 <<MSG
[fly] LCM's multicast self-test failed for $url: this host has no multicast route on loopback.
[fly] Fix it once with:
        sudo ip link set lo multicast on
        sudo ip route add 224.0.0.0/4 dev lo
[fly] or run the flight in a private network namespace: ./pcvpc fly $scenario --isolated
MSG
  exit 1
fi

run_dir=${PCVPC_RUN_DIR:-$ROOT/runs/$(date +%Y%m%d-%H%M%S)}
mkdir -p "$run_dir/logs" "$run_dir/config"
cp "$ROOT"/config/sim.yaml "$run_dir/config/"
"$BIN/pcvpc_mission_config" --scenario "$scenario" --speed "$speed" --passes "$passes" \
  --duration "$duration" --schedule "$schedule" --base "$ROOT/config/controller.yaml" \
  --out "$run_dir/config/controller.yaml" --scenario-out "$run_dir/config/scenario.yaml" \
  --perception-base "$ROOT/config/perception.yaml" \
  --perception-out "$run_dir/config/perception.yaml" \
  --estimator-base "$ROOT/config/estimator.yaml" \
  --estimator-out "$run_dir/config/estimator.yaml" >/dev/null
flown=$run_dir/config/scenario.yaml
echo "[fly] scenario $scenario (as flown: $flown); LCM $url (truth on $truth_url); run dir $run_dir"

export PCVPC_BIN=$BIN PCVPC_CONFIG=$run_dir/config PCVPC_RUN_DIR=$run_dir LCM_URL=$url TRUTH_LCM_URL=$truth_url
export SCENARIO=$flown SPEED=0 PASSES=0 DURATION=0   # the file already holds the overrides
rc=0
"$BIN/pcvpc_procman" "$ROOT/procman/pcvpc.pmd" --script fly --log-dir "$run_dir/logs" \
  --stats "$run_dir/process_stats.json" || rc=$?
((rc == 0)) || echo "[fly] pcvpc_procman exited with $rc (see $run_dir/logs)" >&2

"$BIN/pcvpc_flight_report" --log "$run_dir/flight.lcmlog" --truth-log "$run_dir/truth.lcmlog" \
  --scenario "$flown" --process-stats "$run_dir/process_stats.json" \
  --stalls "$run_dir/stalls.csv" \
  --out "$run_dir" "${plots[@]}"
