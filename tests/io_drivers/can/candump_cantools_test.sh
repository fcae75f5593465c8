#!/usr/bin/env bash
# candump -l of the demo sequence on vcan0 decodes with cantools and svoc_board.dbc into the
# expected signals. Runs inside the VM (label vcan): candump from can-utils, cantools from the venv.
#   candump_cantools_test.sh SENDER PYTHON DECODER DBC WORKDIR
set -euo pipefail
sender=$1 python=$2 decoder=$3 dbc=$4 work=$5
n=20
[[ -x $python ]] || { echo "no cantools python at $python (scripts/test.sh creates the venv)" >&2; exit 1; }
rm -rf "$work"; mkdir -p "$work"; cd "$work"
candump -l vcan0 &
pid=$!
trap 'kill -TERM $pid 2>/dev/null || true' EXIT
sleep 0.5                               # let candump bind before the first frame
"$sender" vcan0 "$n"
sleep 0.5
kill -TERM "$pid"; wait "$pid" || true   # (SIGINT is ignored by background jobs)
log=$(ls candump-*.log)
echo "candump log: $work/$log ($(wc -l <"$log") frames)"
"$python" "$decoder" "$dbc" "$log" "$n"
