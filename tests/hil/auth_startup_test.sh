#!/usr/bin/env bash
# svoc-rt and svoc-plant refuse to start (exit 2, a message naming the file and the fix) without a
# usable command-authentication key, and refuse a udpm URL with ttl > 0 unless [hil] allow_lan
# (docs/HIL.md "Security"). Nothing is opened: no network needed.
#   auth_startup_test.sh BUILD_DIR SOURCE_DIR
set -u
B=$1 S=$2
RT=$B/rt_app/app/svoc-rt PLANT=$B/plant_hil/app/svoc-plant FAULT=$B/rt_app/app/svoc-fault
SC=$S/scenarios/paper/fig09_power_step.toml
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail=0
expect() {  # description, expected rc, text that must appear, command...
  local what=$1 want_rc=$2 text=$3; shift 3
  out=$(timeout 20 "$@" 2>&1); rc=$?
  if [[ $rc -ne $want_rc || $out != *"$text"* ]]; then
    echo "FAIL: $what: rc=$rc (want $want_rc), no \"$text\" in: $out"; fail=1
  else
    echo "ok: $what (rc $rc): $(grep -m1 -F -- "$text" <<<"$out" | cut -c1-160)"
  fi
}
unset SVOC_KEY_FILE
export HOME=$d/home
for bin in "$RT" "$PLANT"; do
  n=$(basename "$bin")
  expect "$n without a key" 2 "svoc-fault keygen" "$bin" -s "$SC"
  expect "$n names the missing file" 2 "$d/home/.config/svoc-hil/ops.key" "$bin" -s "$SC"
done
"$FAULT" keygen "$d/ops.key" > /dev/null || { echo "FAIL: keygen"; exit 1; }
chmod 0644 "$d/ops.key"
for bin in "$RT" "$PLANT"; do
  n=$(basename "$bin")
  expect "$n refuses a 0644 key" 2 "permissions 0644 for '$d/ops.key' are too open" "$bin" -s "$SC" --key-file "$d/ops.key"
  SVOC_KEY_FILE=$d/ops.key expect "$n refuses a 0644 key from \$SVOC_KEY_FILE" 2 "0644" "$bin" -s "$SC"
done
printf '0123\n' > "$d/short.key"; chmod 600 "$d/short.key"
expect "svoc-rt refuses a short key" 2 "too short" "$RT" -s "$SC" --key-file "$d/short.key"
# ttl > 0 without allow_lan
sed 's/7667?ttl=0"/7667?ttl=1"/' "$S/config/svoc.toml" > "$d/lan.toml"
for bin in "$RT" "$PLANT"; do
  expect "$(basename "$bin") refuses ttl=1 without allow_lan" 2 "allow_lan = true" "$bin" -c "$d/lan.toml" -s "$SC"
done
exit $fail
