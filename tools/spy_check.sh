#!/usr/bin/env bash
# One-off check that ./pcvpc spy decodes the project types: inside a private netns (run with
# `unshare -n bash tools/spy_check.sh`), Xvfb + lcm-spy + a publisher of every type; writes /tmp/spy.png.
set -u
ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
Xvfb :77 -screen 0 1280x800x24 >/dev/null 2>&1 &
XV=$!
sleep 1
export DISPLAY=:77
./pcvpc spy --lcm-url 'udpm://239.255.76.67:7667?ttl=0' >/tmp/spy.log 2>&1 &
SPY=$!
sleep 4
./build/tests/lcm_peer send 'udpm://239.255.76.67:7667?ttl=0' 6 >/dev/null 2>&1
xwd -root -silent > /tmp/spy.xwd
/usr/bin/convert /tmp/spy.xwd /tmp/spy.png 2>/dev/null || convert /tmp/spy.xwd /tmp/spy.png
kill $SPY $XV
