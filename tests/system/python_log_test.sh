#!/usr/bin/env bash
# Integration test (run inside scripts/netns.sh): a lock-step HIL run of the paper's power step
# (2 s = 40 000 samples), then the Python LCM bindings + lcm-gen'erated Python types read svoc-rt's
# full-rate log: every sample present, no sequence gap.
#   python_log_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
B=$1 S=$2
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
sc=$S/scenarios/paper/fig09_power_step.toml
"$B/rt_app/app/svoc-fault" keygen "$d/ops.key" > /dev/null  # command authentication (docs/HIL.md "Security")
export SVOC_KEY_FILE=$d/ops.key
"$B/plant_hil/app/svoc-plant" -q -s "$sc" > "$d/plant.out" 2>&1 &
plant=$!
"$B/rt_app/app/svoc-rt" -q -s "$sc" --log "$d/rt.lcmlog" > "$d/rt.out" 2>&1 || { cat "$d/rt.out"; exit 1; }
wait $plant || { cat "$d/plant.out"; exit 1; }
py=$S/build/venv/bin/python
[[ -x $py ]] || py=$B/venv/bin/python
"$py" "$S/scripts/lcmlog_summary.py" "$d/rt.lcmlog" --types "$B/lcm_types/python" --expect 40000
