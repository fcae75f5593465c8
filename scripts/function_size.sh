#!/usr/bin/env bash
# Function size gate: no function in the product code (rt_app, io_drivers, plant_hil; not tests) longer
# than 150 lines or with a cyclomatic complexity above 40, measured by lizard (PyPI, in build/venv).
#   scripts/function_size.sh            exit 0: within the limits; 1: violations (listed); 2: no lizard
# scripts/function_size_allowlist.txt names the functions still over a limit, each with the reason; an
# entry that is no longer over the limit fails the gate too, so the list can only shrink.
set -euo pipefail
cd "$(dirname "$0")/.."
LIZARD=${LIZARD:-build/venv/bin/lizard}
MAX_LENGTH=150
MAX_CCN=40
ALLOW=scripts/function_size_allowlist.txt
[[ -x $LIZARD ]] || { echo "function_size.sh: no $LIZARD (scripts/pyvenv.sh installs it)" >&2; exit 2; }

# "file:function" of every allowlisted entry (comments and blank lines skipped).
mapfile -t allowed < <(sed -e 's/#.*//' -e 's/[[:space:]].*//' "$ALLOW" | grep -v '^$' || true)
# lizard -w: "FILE:LINE: warning: FUNCTION has N NLOC, C CCN, ... L length, ..." per violation.
report=$("$LIZARD" -L "$MAX_LENGTH" -C "$MAX_CCN" -w rt_app io_drivers plant_hil || true)
rc=0
seen=()
while IFS= read -r line; do
  [[ -z $line ]] && continue
  file=${line%%:*}
  func=$(sed -E 's/^[^ ]+: warning: (.*) has [0-9]+ NLOC.*/\1/' <<<"$line")
  key="$file:$func"
  if printf '%s\n' "${allowed[@]}" | grep -qxF -- "$key"; then
    seen+=("$key")
    echo "function_size: allowlisted: $line"
  else
    echo "function_size: OVER THE LIMIT (length $MAX_LENGTH, CCN $MAX_CCN): $line" >&2
    rc=1
  fi
done <<<"$report"
for key in "${allowed[@]}"; do
  if ! printf '%s\n' "${seen[@]}" | grep -qxF -- "$key"; then
    echo "function_size: $key is in $ALLOW but within the limits now (or gone): remove the entry" >&2
    rc=1
  fi
done
((rc == 0)) && echo "function_size: ok (every product function <= $MAX_LENGTH lines and CCN <= $MAX_CCN, ${#allowed[@]} allowlisted)"
exit "$rc"
