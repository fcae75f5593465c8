#!/usr/bin/env bash
# svoc-rt and svoc-plant refuse to start (exit 2, a message naming the file and the fix) without a
# usable command-authentication key, and refuse a udpm URL with ttl > 0 unless [hil] allow_lan, a
# repeated / malformed URL option, or the ops bus on the control bus (docs/HIL.md "Security").
# Nothing is opened: no network needed.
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
# The URLs are parsed once, strictly: LCM keeps the LAST of a repeated option (?ttl=0&ttl=1 sent with
# TTL 1 past the allow_lan guard); a malformed URL is exit 2 with the reason, not exit 1 "run under
# scripts/netns.sh"; ops_url and control_url are compared by group and port.
"$FAULT" keygen "$d/good.key" > /dev/null || { echo "FAIL: keygen"; exit 1; }
export SVOC_KEY_FILE=$d/good.key
sed 's/7667?ttl=0"/7667?ttl=0\&ttl=1"/' "$S/config/svoc.toml" > "$d/twice.toml"
sed 's|"udpm://239.255.76.67:7667?ttl=0"|"udpm://239.255.76.67"|' "$S/config/svoc.toml" > "$d/noport.toml"
sed 's|7668?ttl=0"|7667?ttl=0\&recv_buf_size=65536"|' "$S/config/svoc.toml" > "$d/samebus.toml"
grep -q 'ttl=0&ttl=1' "$d/twice.toml" && grep -q '"udpm://239.255.76.67"' "$d/noport.toml" &&
  grep -q '7667?ttl=0&recv_buf_size' "$d/samebus.toml" || { echo "FAIL: test configs not made"; exit 1; }
for bin in "$RT" "$PLANT"; do
  n=$(basename "$bin")
  expect "$n refuses a repeated ttl" 2 "control_url: \"udpm://239.255.76.67:7667?ttl=0&ttl=1\": option ttl is given twice" \
    "$bin" -c "$d/twice.toml" -s "$SC"
  expect "$n refuses a URL without a port (exit 2, the reason)" 2 "no port" "$bin" -c "$d/noport.toml" -s "$SC"
  expect "$n refuses ops_url on the control bus" 2 "ops_url: is the same bus as control_url" "$bin" -c "$d/samebus.toml" -s "$SC"
done
expect "svoc-fault refuses a repeated ttl" 2 "option ttl is given twice" "$FAULT" --config "$d/twice.toml" --dry-run sag a 0.1pu
expect "svoc-rt refuses --ops-url with a repeated ttl" 2 "--ops-url \"udpm://239.255.76.67:7668?ttl=0&ttl=1\": option ttl is given twice" \
  "$RT" -s "$SC" --ops-url 'udpm://239.255.76.67:7668?ttl=0&ttl=1'
expect "svoc-rt refuses --ops-url on the control bus" 2 "is the control bus" "$RT" -s "$SC" --ops-url 'udpm://239.255.76.67:7667?ttl=0&recv_buf_size=65536'
exit $fail
