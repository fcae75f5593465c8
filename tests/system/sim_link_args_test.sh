#!/usr/bin/env bash
# svoc-sim's link options (docs/CONTROL_DESIGN.md section 13.7): a --link outside its forms, loss
# options without a split link, a loss out of range and a split link with a microgrid scenario are bad
# input (exit 2, naming the option and the allowed forms); a split run prints the link it ran over.
#   sim_link_args_test.sh BUILD_DIR SOURCE_DIR
set -u
B=$1 S=$2
SIM=$B/rt_app/app/svoc-sim
SC=$S/scenarios/paper/fig09_power_step.toml
fail=0
expect() {  # description, expected rc, text that must appear, command...
  local what=$1 want_rc=$2 text=$3; shift 3
  out=$(timeout 120 "$@" 2>&1); rc=$?
  if [[ $rc -ne $want_rc || $out != *"$text"* ]]; then
    echo "FAIL: $what: rc=$rc (want $want_rc), no \"$text\" in: $out"; fail=1
  else
    echo "ok: $what (rc $rc): $(grep -m1 -F -- "$text" <<<"$out" | cut -c1-200)"
  fi
}
expect "--link can:2M" 2 "--link 'can:2M': allowed forms: per-sample, can:<rate>" "$SIM" -s "$SC" --no-timeseries --link can:2M
expect "--link canfd:1M" 2 "canfd:<nominal>/<data>" "$SIM" -s "$SC" --no-timeseries --link canfd:1M
expect "--link-loss without a split link" 2 "--link-loss*: needs a split link" "$SIM" -s "$SC" --no-timeseries --link-loss 0.01
expect "--link-loss 0.9" 2 "--link-loss" "$SIM" -s "$SC" --no-timeseries --link can:1M --link-loss 0.9
mg=$(ls "$S"/scenarios/microgrid/*.toml | head -1)
expect "a split link with a microgrid scenario" 2 "is a microgrid scenario" "$SIM" -s "$mg" --no-timeseries --link canfd:1M/5M
expect "a split run over CAN FD 1/5 says which link" 0 \
  "link canfd:1M/5M: split (slow-on-host), exchange 2500.0 Hz (20 kHz / 8), D = 16 samples" "$SIM" -s "$SC" --no-timeseries --link canfd:1M/5M
exit $fail
