#!/usr/bin/env bash
# Integration: lcm-spy's receive path sees CAMERA at its real rate. In a private network namespace
# lcm-logplayer plays a recorded flight (every channel, speed 1) while a Java subscriber on
# Debian's lcm.jar, with the exact URL ./pcvpc spy listens on (./pcvpc spy --print-url) and its
# socket sized as ./pcvpc spy sizes it (PcvpcLcmUrl), decodes the CAMERA frames: >= 95 % of the
# log's frames arrive. For comparison it also counts with the bare URL (not asserted). The host's
# net.core.rmem_max is only read (it is global, read-only inside the namespace).
set -euo pipefail
ROOT=$1
BIN=$2
FLIGHT=$3
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
LOG=$FLIGHT/flight.lcmlog
test -s "$LOG" || { echo "no recorded flight in $FLIGHT"; exit 1; }
frames=$("$BIN/bin/pcvpc_logdump" "$LOG" --channel CAMERA 2>/dev/null | wc -l)
((frames > 100)) || { echo "only $frames CAMERA frames in $LOG"; exit 1; }
# Count for the log's length plus 4 s [s] (pcvpc_logdump prints each event's time from the first).
seconds=$("$BIN/bin/pcvpc_logdump" "$LOG" 2>/dev/null | tail -1 | awk '{printf "%d", $1 + 4}')
url=$("$ROOT/pcvpc" spy --print-url)
[[ $url == *recv_buf_size=* ]] || { echo "./pcvpc spy listens on $url: no receive buffer size"; exit 1; }
echo "net.core.rmem_max $(cat /proc/sys/net/core/rmem_max), ./pcvpc spy URL $url"
CP=/usr/share/java/lcm.jar:$BIN/lcmtypes/pcvpc_lcmtypes.jar:$BIN/tools/java/classes
count() {  # url -> "received N decoded M"
  cat > "$TMP/run.sh" <<SH
set -e
ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
rm -f "$TMP/java.err"
java -Djava.net.preferIPv4Stack=true -Xmx256m -cp "$CP" PcvpcFrameCount '$1' CAMERA $seconds \
  >"$TMP/count.txt" 2>"$TMP/java.err" &
j=\$!
for i in \$(seq 100); do grep -q subscribed "$TMP/java.err" 2>/dev/null && break; sleep 0.1; done
lcm-logplayer --lcm-url='$1' "$LOG" >/dev/null
wait \$j
SH
  unshare -n bash "$TMP/run.sh"
  cat "$TMP/count.txt"
}
bare=$(count 'udpm://239.255.76.67:7667?ttl=0')
echo "bare URL: $bare of $frames frames"
spy=$(count "$url")
grep 'LCM-Java' "$TMP/java.err" || true
echo "./pcvpc spy URL: $spy of $frames frames"
decoded=$(echo "$spy" | awk '{print $4}')
awk -v d="$decoded" -v n="$frames" 'BEGIN { exit !(d >= 0.95 * n) }' \
  || { echo "lcm-spy's receive path decoded $decoded of $frames CAMERA frames"; exit 1; }
echo "spy CAMERA rate passed"
