#!/usr/bin/env bash
# Integration, real time: two flights on one host (DESIGN §11, one flight per bus), inside a private
# network namespace (loopback only, multicast routed to lo). Two ./pcvpc fly runs (tools/fly.sh)
# start 1.5 s apart with different missions — the default (quarter circle at 8 m/s) and Table I
# start 1 (gate_reach_1, 10 s) — each with its own run directory under one runs folder (as two
# runs started in the same second get).
#   own_buses  — nothing forced: each flight picks an LCM URL of its own. Both succeed; run
#                directories, flight ids and URLs differ; each flight's log holds messages
#                stamped with its own id (PCVPC_FLIGHT_ID reached its nodes), none with the other's.
#   shared_bus — both forced onto one --lcm-url: both still succeed, because every node drops what
#                another flight's nodes publish and counts it (NODE_HEALTH dropped_foreign > 0 in
#                each node of each flight); each flight's log keeps its own messages (flight.lcmlog)
#                and all it heard (bus.lcmlog, which holds the other flight's id).
# Prints each flight's verdict, image -> CONTROL latency and the wall time of the pair.
set -euo pipefail
ROOT=$1
BIN=$2
MODE=$3
TMP=$(mktemp -d)
trap '[[ -n ${PCVPC_KEEP_TMP:-} ]] || rm -rf "$TMP"' EXIT

source "$ROOT/tests/runner/flight_checks.sh"
json_num() { grep -o "\"$1\": [-0-9.e+]*" "$2" | head -1 | awk '{print $2}'; }
json_str() { grep -o "\"$1\": \"[^\"]*\"" "$2" | head -1 | cut -d'"' -f4; }

# Each flight draws its own id (an exported one would be shared by both).
unset PCVPC_FLIGHT_ID

case $MODE in
  own_buses) forced=() ;;
  shared_bus) forced=(--lcm-url 'udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608') ;;
  *) echo "usage: two_flights_test.sh ROOT BUILD own_buses|shared_bus" >&2; exit 2 ;;
esac

cat >"$TMP/pair.sh" <<'SH'
set -euo pipefail
ROOT=$1 BIN=$2 TMP=$3
shift 3
ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
export PCVPC_IN_NETNS=1 PCVPC_BUILD_DIR=$BIN PCVPC_RUNS_DIR=$TMP/runs
unset PCVPC_RUN_DIR
fly() {  # NAME SCENARIO [fly.sh options]
  local name=$1 t0=$SECONDS rc=0
  shift
  "$ROOT/tools/fly.sh" "$@" --no-plots >"$TMP/$name.txt" 2>&1 || rc=$?
  echo "$rc $((SECONDS - t0))" >"$TMP/$name.rc"
}
# Two runs started in the same second get a directory each (a scenario that does not exist stops
# them right after creating it).
for i in 1 2; do
  PCVPC_RUNS_DIR=$TMP/same_second "$ROOT/tools/fly.sh" no_such_scenario >/dev/null 2>&1 &
done
wait
fly a quarter_circle "$@" &
sleep 1.5
fly b gate_reach_1 --duration 10 "$@" &
wait
SH
t0=$SECONDS
unshare -n bash "$TMP/pair.sh" "$ROOT" "$BIN" "$TMP" "${forced[@]}"
wall=$((SECONDS - t0))

declare -A dir id url truth
for f in a b; do
  read -r rc secs <"$TMP/$f.rc" || { echo "flight $f: fly.sh did not finish"; tail -20 "$TMP/$f.txt"; exit 1; }
  echo "--- flight $f: fly.sh exit $rc after $secs s"
  grep '^\[fly\]' "$TMP/$f.txt" | grep -v '^\[fly\] watch' || true
  grep -E 'SUCCESS|FAILED|latency' "$TMP/$f.txt" || true
  dir[$f]=$(sed -n 's/^\[fly\] flight [0-9]*: .*; run dir \(.*\)$/\1/p' "$TMP/$f.txt")
  [[ -n ${dir[$f]} && -s ${dir[$f]}/flight.json ]] || { echo "flight $f: no run directory"; tail -20 "$TMP/$f.txt"; exit 1; }
  id[$f]=$(json_num flight_id "${dir[$f]}/flight.json")
  url[$f]=$(json_str lcm_url "${dir[$f]}/flight.json")
  truth[$f]=$(json_str truth_lcm_url "${dir[$f]}/flight.json")
  [[ ${id[$f]} =~ ^[1-9][0-9]*$ ]] || { echo "flight $f: flight id '${id[$f]}' is not a positive integer"; exit 1; }
done
echo "pair of flights: $wall s wall time"

(($(find "$TMP/same_second" -mindepth 1 -maxdepth 1 -type d | wc -l) == 2)) \
  || { echo "two runs started together share a run directory"; ls "$TMP/same_second"; exit 1; }
[[ ${dir[a]} != "${dir[b]}" ]] || { echo "both flights wrote to ${dir[a]}"; exit 1; }
(($(find "$TMP/runs" -mindepth 1 -maxdepth 1 -type d | wc -l) == 2)) || { echo "expected two run directories"; ls "$TMP/runs"; exit 1; }
[[ ${id[a]} != "${id[b]}" ]] || { echo "both flights have id ${id[a]}"; exit 1; }
[[ ${truth[a]} != "${truth[b]}" ]] || { echo "both flights' truth on ${truth[a]}"; exit 1; }
for f in a b; do
  [[ -s ${dir[$f]}/summary.json ]] || { echo "flight $f: no summary.json"; tail -20 "$TMP/$f.txt"; exit 1; }
done

# Events of an LCM log by the flight id each carries (the int64 after utime, at byte 16 of every
# project message): "ID COUNT" lines.
ids_in_log() {
  perl -e '
    open(my $in, "<:raw", $ARGV[0]) or die "$ARGV[0]: $!\n";
    my %n;
    while (read($in, my $h, 28) == 28) {
      my (undef, undef, undef, $c, $d) = unpack("N q> q> l> l>", $h);
      read($in, my $b, $c + $d) == $c + $d or last;
      $n{unpack("q>", substr($b, $c + 16, 8))}++ if $d >= 24;
    }
    print "$_ $n{$_}\n" for sort keys %n;' "$1"
}
has_id() { ids_in_log "$1" | awk -v id="$2" '$1 == id { found = 1 } END { exit !found }'; }

other() { [[ $1 == a ]] && echo b || echo a; }
# The id reached every process of the flight (PCVPC_FLIGHT_ID): its nodes stamped it.
for f in a b; do
  has_id "${dir[$f]}/flight.lcmlog" "${id[$f]}" \
    || { echo "flight $f's log holds no message stamped with its id ${id[$f]}"; exit 1; }
done
case $MODE in
  own_buses)
    [[ ${url[a]} != "${url[b]}" ]] || { echo "both flights flew on ${url[a]}"; exit 1; }
    for f in a b; do
      o=$(other $f)
      if has_id "${dir[$f]}/flight.lcmlog" "${id[$o]}"; then
        echo "flight $f's log holds messages of flight $o (id ${id[$o]})"; exit 1
      fi
      [[ ! -e ${dir[$f]}/bus.lcmlog ]] || { echo "flight $f heard another flight"; exit 1; }
    done
    ;;
  shared_bus)
    [[ ${url[a]} == "${url[b]}" ]] || { echo "the forced URL was not flown: ${url[a]} vs ${url[b]}"; exit 1; }
    for f in a b; do
      o=$(other $f)
      [[ -s ${dir[$f]}/bus.lcmlog ]] || { echo "flight $f: no bus.lcmlog (no message of another flight id heard)"; exit 1; }
      has_id "${dir[$f]}/bus.lcmlog" "${id[$o]}" \
        || { echo "flight $f's bus.lcmlog holds nothing of flight $o (id ${id[$o]})"; exit 1; }
      if has_id "${dir[$f]}/flight.lcmlog" "${id[$o]}"; then
        echo "flight $f's flight.lcmlog kept messages of flight $o"; exit 1
      fi
      "$BIN/bin/pcvpc_logdump" "${dir[$f]}/flight.lcmlog" --channel NODE_HEALTH >"$TMP/$f.health" 2>/dev/null
      for n in sim perception estimator controller; do
        last=$(grep " node=$n " "$TMP/$f.health" | tail -1 || true)
        [[ -n $last ]] || { echo "flight $f: no NODE_HEALTH from $n"; exit 1; }
        foreign=$(echo "$last" | grep -o ' dropped_foreign=[0-9]*' | cut -d= -f2 || true)
        [[ -n $foreign ]] || { echo "pcvpc_logdump prints no dropped_foreign in NODE_HEALTH"; exit 1; }
        echo "flight $f $n: dropped_foreign=$foreign"
        ((foreign > 0)) || { echo "flight $f: $n dropped no message of flight $o"; exit 1; }
      done
    done
    ;;
esac

failed=0
for f in a b; do
  s=${dir[$f]}/summary.json
  echo "flight $f ($(json_str scenario "${dir[$f]}/flight.json")): success $(json_bool success "$s"), latency p50 $(json_num latency_p50_ms "$s") ms, p99 $(json_num latency_p99_ms "$s") ms (without stalls $(json_num latency_p99_ms_no_stall "$s") ms)"
  [[ $(json_bool success "$s") == true ]] || { echo "flight $f failed"; failed=1; }
done
((failed == 0)) || exit 1
echo "two flights on one host ($MODE): both succeeded"
