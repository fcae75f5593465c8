#!/usr/bin/env bash
# Integration test (inside scripts/netns.sh): lcm-spy (scripts/lcm_spy.sh, Debian's liblcm-java + the
# project's lcm-gen Java types) under Xvfb on the ops bus of a running lock-step HIL. Checked: lcm-spy
# finds every svoc_lcm type on its class path (one per lcm_types/*.lcm), its window is up and shows
# something, and a screenshot is saved (BUILD/tests/system/console/artifacts/lcm_spy.png).
#   lcm_spy_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
B=$1 S=$2
d=$(mktemp -d)
art=$B/tests/system/console/artifacts
mkdir -p "$art"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -rf "$d"; }
trap cleanup EXIT
"$B/rt_app/app/svoc-fault" keygen "$d/ops.key" > /dev/null
export SVOC_KEY_FILE=$d/ops.key
sc=$S/scenarios/hil/console_steady.toml
"$B/plant_hil/app/svoc-plant" -q -s "$sc" --steps 4000000 > "$d/plant.out" 2>&1 & pids+=($!)
"$B/rt_app/app/svoc-rt" -q -s "$sc" --steps 4000000 > "$d/rt.out" 2>&1 & pids+=($!)
# a display number of our own: the netns has its own abstract sockets, the lock file is per host
disp=$((100 + $$ % 800))
Xvfb ":$disp" -screen 0 1024x700x24 -nolisten tcp > "$d/xvfb.out" 2>&1 & pids+=($!)
for _ in $(seq 50); do [[ -e /tmp/.X11-unix/X$disp ]] && break; sleep 0.1; done
DISPLAY=":$disp" SVOC_BUILD=$B "$S/scripts/lcm_spy.sh" > "$d/spy.out" 2>&1 & pids+=($!)
sleep 12
DISPLAY=":$disp" import -window root "$art/lcm_spy.png"
n_types=$(ls "$S"/lcm_types/*.lcm | wc -l)
cat "$d/spy.out"
grep -q "^Found $n_types LCM types" "$d/spy.out" || { echo "FAIL: lcm-spy did not find the $n_types svoc_lcm types"; exit 1; }
# the spy's table (light grey on the black root window) covers a good part of the screen
mean=$(convert "$art/lcm_spy.png" -colorspace Gray -format '%[fx:mean]' info:)
awk -v m="$mean" 'BEGIN { exit !(m > 0.2) }' || { echo "FAIL: the screenshot is blank (mean grey $mean)"; exit 1; }
grep -q "TTL set to zero" "$d/spy.out" || { echo "FAIL: lcm-spy not on the ttl=0 ops bus"; exit 1; }
echo "lcm-spy: $n_types types, screenshot $art/lcm_spy.png (mean grey $mean)"
