#!/usr/bin/env bash
# Command-line values that were accepted or ignored silently (docs/RELIABILITY.md "Bad input"):
# svoc-rt --histogram to an unwritable path, --steps -5 / an overflowing --steps (svoc-rt, svoc-plant),
# svoc-board-emu's default config path (was relative to the working folder), and svoc-rt's start
# line naming a refused SCHED_FIFO (it said "FIFO 80, degraded: none" before the loop thread's
# setup). Nothing here opens the network (loopback front end, no ops bus).
#   cli_args_test.sh BUILD_DIR SOURCE_DIR
set -u
B=$1 S=$2
RT=$B/rt_app/app/svoc-rt PLANT=$B/plant_hil/app/svoc-plant EMU=$B/plant_hil/board_emulator/svoc-board-emu
SC=$S/scenarios/paper/fig09_power_step.toml
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail=0
"$B/rt_app/app/svoc-fault" keygen "$d/ops.key" > /dev/null || { echo "FAIL: keygen"; exit 1; }
export SVOC_KEY_FILE=$d/ops.key  # so the key check is not what refuses the command lines below
expect() {  # description, expected rc, text that must appear, command...
  local what=$1 want_rc=$2 text=$3; shift 3
  out=$(cd / && timeout 60 "$@" 2>&1); rc=$?
  if [[ $rc -ne $want_rc || $out != *"$text"* ]]; then
    echo "FAIL: $what: rc=$rc (want $want_rc), no \"$text\" in: $out"; fail=1
  else
    echo "ok: $what (rc $rc): $(grep -m1 -F -- "$text" <<<"$out" | cut -c1-160)"
  fi
}
expect "svoc-rt --histogram to an unwritable path" 2 "--histogram $d/no/such/dir/h.txt: cannot create" \
  "$RT" --frontend loopback -s "$SC" --steps 10 --histogram "$d/no/such/dir/h.txt"
expect "svoc-rt --histogram written" 0 "run ended" "$RT" --frontend loopback -s "$SC" --steps 10 --histogram "$d/h.txt"
[[ -s $d/h.txt ]] || { echo "FAIL: no histogram written"; fail=1; }
for bin in "$RT --frontend loopback" "$PLANT"; do
  n=$(basename "${bin%% *}")
  for v in -5 0 99999999999999999999; do
    # shellcheck disable=SC2086  # $bin carries the front end option
    expect "$n --steps $v" 2 "--steps: Value $v not in range" $bin -s "$SC" --steps "$v"
  done
done
# svoc-plant --inverter-key K=FILE: K in 1..N of a microgrid scenario of 2..4 inverters, a usable key
# file, once per inverter; anything else is exit 2 naming the option, before any bus is opened.
MG=$S/scenarios/microgrid/island_two_equal.toml
expect "svoc-plant --inverter-key 3 of 2" 2 "--inverter-key 3=$d/ops.key: give K=FILE with the inverter K in 1..2" \
  "$PLANT" -s "$MG" --inverter-key "3=$d/ops.key"
expect "svoc-plant --inverter-key without K" 2 "give K=FILE with the inverter K in 1..2" "$PLANT" -s "$MG" --inverter-key "$d/ops.key"
expect "svoc-plant --inverter-key on a single-inverter scenario" 2 "is not a microgrid scenario of 2..4 inverters" \
  "$PLANT" -s "$SC" --inverter-key "1=$d/ops.key"
expect "svoc-plant --inverter-key to a missing file" 2 "--inverter-key 2=$d/none.key: inverter 2: $d/none.key" \
  "$PLANT" -s "$MG" --inverter-key "2=$d/none.key"
expect "svoc-plant --inverter-key twice for one inverter" 2 "inverter 1's key is given twice" \
  "$PLANT" -s "$MG" --inverter-key "1=$d/ops.key" --inverter-key "1=$d/ops.key"
expect "svoc-board-emu --samples -5" 2 "--samples" "$EMU" --serial-fd 99 -s "$SC" --samples -5
# svoc-board-emu --mode split: a link that is not a split one, an unknown form, --link without the
# split mode, the split mode on serial: exit 2 naming the option, before any socket is opened.
expect "svoc-board-emu --mode split --link per-sample" 2 "--link per-sample: --mode split needs a split link" \
  "$EMU" --can vcan0 --mode split --link per-sample -s "$SC"
expect "svoc-board-emu --mode split --link bogus" 2 "--link 'bogus': allowed forms: per-sample, can:<rate>" \
  "$EMU" --can vcan0 --mode split --link bogus -s "$SC"
expect "svoc-board-emu --link without --mode split" 2 "--link: needs --mode split" "$EMU" --can vcan0 --link can:1M -s "$SC"
expect "svoc-board-emu --mode split on serial" 2 "--mode split runs over --can only" "$EMU" --serial-fd 99 --mode split -s "$SC"
# svoc-rt --frontend can --link: a bad form, a bus on which no exchange fits, a physical interface
# without --arm: exit 2 naming the reason, nothing opened.
expect "svoc-rt --link bogus" 2 "--link 'bogus': allowed forms" "$RT" --frontend can -s "$SC" --link bogus
expect "svoc-rt --link that does not fit" 2 "--link can:125k: the periodic frames alone exceed" \
  "$RT" --frontend can -s "$SC" --link can:125k --link-max-load 0.05
expect "svoc-rt --link on can0 without --arm" 2 "drives REAL hardware (not vcan): refusing without --arm" \
  "$RT" --frontend can --can-if can0 -s "$SC" --link can:1M
# From another working folder with the default --config: the parameter table is found (then the
# bogus fd fails to open: exit 1, not a config error).
expect "svoc-board-emu's default config from /" 1 "svoc-board-emu" "$EMU" --serial-fd 99 -s "$SC" --samples 10
if [[ $out == *"config/svoc.toml"* ]]; then echo "FAIL: svoc-board-emu did not find its default config from /: $out"; fail=1; fi
# A refused SCHED_FIFO (an unprivileged user with RLIMIT_RTPRIO 0) is in the start line.
if command -v setpriv > /dev/null && command -v prlimit > /dev/null && [[ $EUID -eq 0 ]]; then
  expect "svoc-rt's start line after a refused SCHED_FIFO" 0 "FIFO 80 REFUSED (SCHED_OTHER) cpus [], degraded: fifo" \
    setpriv --reuid=65534 --regid=65534 --clear-groups -- prlimit --rtprio=0 -- \
    "$RT" --frontend loopback -s "$SC" --steps 100 --priority 80 --no-mlock
else
  echo "skipped: the start line under a refused SCHED_FIFO (needs root for setpriv)"
fi
exit $fail
