#!/usr/bin/env bash
# Integration: a lockstep flight log (1) decodes completely with the types jar (what lcm-spy
# uses), (2) replays deterministically through the controller and the estimator, and (3) a
# controller config with the perception objective off changes the replay report.
set -euo pipefail
BIN=$1
SRC=$2
JAVA_CLASSES=$3
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

"$BIN/bin/pcvpc_lockstep" gate_reach_3 --out "$TMP/flight" --log >/dev/null 2>"$TMP/lockstep.err" || true
test -s "$TMP/flight/flight.lcmlog" || { echo "no flight log"; cat "$TMP/lockstep.err"; exit 1; }

java -cp /usr/share/java/lcm.jar:"$BIN/lcmtypes/pcvpc_lcmtypes.jar":"$JAVA_CLASSES" PcvpcLogCheck \
  "$BIN/lcmtypes/pcvpc_lcmtypes.jar" "$TMP/flight/flight.lcmlog" | tee "$TMP/jar.txt"
for ch in IMU VELOCITY HEADING CAMERA TAG STATE_ESTIMATE CONTROL MPC_PLAN REFERENCE SIM_TRUTH SIM_STATUS; do
  grep -q "^$ch decoded [1-9][0-9]* failed 0$" "$TMP/jar.txt" || { echo "channel $ch missing or undecodable"; exit 1; }
done

for node in controller estimator perception; do
  "$BIN/bin/pcvpc_replay" --log "$TMP/flight/flight.lcmlog" --node $node --out "$TMP/r1_$node" >/dev/null
  "$BIN/bin/pcvpc_replay" --log "$TMP/flight/flight.lcmlog" --node $node --out "$TMP/r2_$node" >/dev/null
  if [[ $node == controller ]]; then
    # MPC_PLAN carries the measured solve time; the commands and references must be identical.
    diff <("$BIN/bin/pcvpc_logdump" "$TMP/r1_$node/replay.lcmlog" --channel 'CONTROL|REFERENCE') \
         <("$BIN/bin/pcvpc_logdump" "$TMP/r2_$node/replay.lcmlog" --channel 'CONTROL|REFERENCE') >/dev/null \
      || { echo "$node replay not deterministic"; exit 1; }
  else
    cmp "$TMP/r1_$node/replay.lcmlog" "$TMP/r2_$node/replay.lcmlog" || { echo "$node replay not deterministic"; exit 1; }
  fi
  test -s "$TMP/r1_$node/report.json"
done
# Replaying a lockstep log with the recorded tick phase reproduces the recorded plans exactly.
grep -q '"diff_u0_max": 0,' "$TMP/r1_controller/report.json" || { echo "no plan matched the recording"; exit 1; }
if grep -Eq '"diff_u0_max": ([1-9]|0\.[0-9]*[1-9])' "$TMP/r1_controller/report.json"; then
  echo "controller replay differs from the recorded plans"; exit 1
fi
if grep -Eq '"diff_v_mps": ([1-9]|0\.[0-9]*[1-9])' "$TMP/r1_estimator/report.json"; then
  echo "estimator replay differs from the recorded estimates"; exit 1
fi
# Solve times differ run to run; everything else in the controller report must match.
strip_times() { sed -E 's/"(solve_ms|wall_s)": [0-9.e+-]+/"\1": X/g' "$1"; }
diff <(strip_times "$TMP/r1_controller/report.json") <(strip_times "$TMP/r2_controller/report.json") >/dev/null \
  || { echo "controller replay reports differ"; exit 1; }

printf 'ocp:\n  perception_objective: false\n' > "$TMP/no_perception.yaml"
"$BIN/bin/pcvpc_replay" --log "$TMP/flight/flight.lcmlog" --node controller --config "$TMP/no_perception.yaml" \
  --out "$TMP/r3" >/dev/null
if diff <(strip_times "$TMP/r1_controller/report.json") <(strip_times "$TMP/r3/report.json") >/dev/null; then
  echo "perception objective off did not change the controller replay"; exit 1
fi
grep -q '"cost_perception": 0[,}]' "$TMP/r3/report.json" || { echo "perception cost not zero with the objective off"; exit 1; }
echo "replay and jar checks passed"
