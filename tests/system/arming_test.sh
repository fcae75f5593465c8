#!/usr/bin/env bash
# svoc-rt refuses to drive REAL hardware (a CAN interface that is not vcan*, a serial device that is
# not a pty) without --arm: exit 2, a message naming the device, and nothing opened. The virtual
# links are not refused for arming (they may fail later for other reasons, e.g. no vcan0 here).
#   arming_test.sh SVOC_RT_BINARY
set -u
RT=$1
fail=0
expect_refused() {  # description, args...
  local what=$1; shift
  out=$("$RT" "$@" 2>&1); rc=$?
  if [[ $rc -ne 2 || $out != *"refusing without --arm"* ]]; then
    echo "FAIL: $what: rc=$rc, output: $out"; fail=1
  else
    echo "ok: $what refused (rc 2): ${out%%$'\n'*}"
  fi
}
expect_not_refused() {
  local what=$1; shift
  out=$(timeout 20 "$RT" "$@" 2>&1); rc=$?
  if [[ $out == *"refusing without --arm"* ]]; then
    echo "FAIL: $what was refused for arming: $out"; fail=1
  else
    echo "ok: $what not refused for arming (rc $rc)"
  fi
}
expect_refused "CAN on can0" --frontend can --can-if can0 --steps 10
expect_refused "serial on /dev/ttyUSB0" --frontend serial --serial-dev /dev/ttyUSB0 --steps 10
expect_refused "serial on /dev/null" --frontend serial --serial-dev /dev/null --steps 10
expect_not_refused "CAN on vcan9" --frontend can --can-if vcan9 --steps 10
expect_not_refused "serial on a pty path" --frontend serial --serial-dev /dev/pts/999 --steps 10
tmp=$(mktemp -d); ln -s /dev/null "$tmp/tty"; ln -s /dev/pts/ptmx "$tmp/pty"
expect_refused "serial on a symlink to /dev/null" --frontend serial --serial-dev "$tmp/tty" --steps 10
expect_not_refused "serial on a symlink into /dev/pts" --frontend serial --serial-dev "$tmp/pty" --steps 10
rm -rf "$tmp"
# With --arm the refusal is gone (and the missing device is the error instead).
out=$("$RT" --frontend serial --serial-dev /dev/ttyUSB0 --arm --steps 10 2>&1); rc=$?
if [[ $out == *"refusing without --arm"* || $out != *"ARMED"* ]]; then echo "FAIL: --arm: $out"; fail=1; else echo "ok: --arm accepted (rc $rc, no such device)"; fi
exit $fail
