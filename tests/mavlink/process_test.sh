#!/usr/bin/env bash
# pcvpc_mavlink as a process, inside a private network namespace (unshare -n; lo up with
# multicast and the 224.0.0.0/4 route), so no packet can leave the machine: the bridge on LCM
# (udpm, ttl=0) and on UDP 127.0.0.1 to mavlink_e2e_peer, which is both a fake autopilot and an
# LCM client of the stack. Needs root (CI runs as root); fails, never skips, without it.
#   process_test.sh BUILD_DIR
set -euo pipefail
BIN=$1
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cat >"$TMP/inner.sh" <<INNER
set -eu
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
URL='udpm://239.255.76.77:7677?ttl=0'
'$BIN/tests/mavlink_e2e_peer' "\$URL" 14650 4242 4 >'$TMP/peer.txt' 2>&1 & peer=\$!
sleep 0.3
'$BIN/bin/pcvpc_mavlink' --mavlink udp://127.0.0.1:14650 --lcm-url "\$URL" --flight-id 4242 \
  >'$TMP/bridge.out' 2>'$TMP/bridge.err' & bridge=\$!
rc=0
wait \$peer || rc=\$?
kill -TERM \$bridge
brc=0
wait \$bridge || brc=\$?
echo "bridge exit \$brc" >>'$TMP/bridge.err'
[ \$brc -eq 0 ] || rc=1
exit \$rc
INNER
rc=0
unshare -n sh "$TMP/inner.sh" || rc=$?
cat "$TMP/peer.txt"
echo "--- pcvpc_mavlink:"
cat "$TMP/bridge.out" "$TMP/bridge.err"
grep -qx 'mavlink: flight id 4242' "$TMP/bridge.out" || { echo "the bridge did not announce its flight"; rc=1; }
grep -q 'all checks passed' "$TMP/peer.txt" || rc=1
exit $rc
