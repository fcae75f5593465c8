#!/usr/bin/env bash
# The HIL demo with the operator console open on it, from a fresh clone on Debian 12 (root or sudo):
#   scripts/demo_console.sh [--minutes 30] [OUT_DIR]        (default out/console_demo; Ctrl-C ends it)
# svoc-plant + svoc-rt in lock-step over LCM in a private network namespace (scripts/netns.sh), at
# P* = 600 W with no scenario events, svoc-console on 127.0.0.1:8765 in the same namespace, and
# chromium opened on it there (--app window when a display is set; without one: headless, a sag of
# phase a to 0.1 pu is played through the console and a screenshot saved to OUT_DIR/console.png).
# The page lists past runs from out/ (scripts/demo.sh writes some). docs/CONSOLE.md.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ ${1:-} == --inside ]]; then
  shift
  OUT=$1 MIN=$2
  B=build
  SC=scenarios/hil/console_steady.toml
  steps=$((MIN * 60 * 30000))   # more samples than the run can reach: it is stopped by time or Ctrl-C
  pids=()
  trap 'kill -INT "${pids[@]}" 2>/dev/null; wait' EXIT
  $B/plant_hil/app/svoc-plant -q -s $SC --steps $steps > "$OUT/plant.out" 2>&1 & pids+=($!)
  $B/rt_app/app/svoc-rt -q -s $SC --steps $steps > "$OUT/rt.out" 2>&1 & pids+=($!)
  cpus=(); (($(nproc) > 1)) && cpus=(taskset -c 1)   # off svoc-rt's CPU 0 ([rt] cpus)
  "${cpus[@]}" scripts/svoc-console --token-file "$OUT/token" --runs out > "$OUT/console.out" 2> "$OUT/console.err" & pids+=($!)
  url="http://127.0.0.1:8765/?token=$(cat "$OUT/token")"
  for _ in $(seq 100); do grep -q serving "$OUT/console.out" 2>/dev/null && break; sleep 0.1; done
  grep serving "$OUT/console.out"
  chrome=(chromium --no-first-run --user-data-dir="$OUT/chromium")
  ((EUID == 0)) && chrome+=(--no-sandbox)
  if [[ -n ${DISPLAY:-}${WAYLAND_DISPLAY:-} ]]; then
    echo "demo_console: opening $url (close the window or Ctrl-C to stop)"
    "${chrome[@]}" --app="$url" > "$OUT/chromium.out" 2>&1 || true
  else
    echo "demo_console: no display: headless; playing 'sag a 0.1pu --for 1.5s' from the console"
    sleep 5
    auth="Authorization: Bearer $(cat "$OUT/token")"
    curl -s -H "$auth" -H 'Content-Type: application/json' -d '{"cmd":"sag","phases":"a","residual":0.1,"for_s":1.5}' \
      http://127.0.0.1:8765/api/command | /usr/bin/python3 -c 'import json,sys; r=json.load(sys.stdin); print(r["output"]); print("exit", r["rc"])'
    sleep 2
    "${chrome[@]}" --headless=new --disable-gpu --window-size=1400,1400 --virtual-time-budget=3000 \
      --screenshot="$OUT/console.png" "$url" > "$OUT/chromium.out" 2>&1
    echo "demo_console: screenshot $OUT/console.png; the HIL and the console run for $MIN min (Ctrl-C stops)."
    ns=(-n); ((EUID == 0)) || ns=(-U -n --preserve-credentials)   # netns.sh adds a user namespace when not root
    echo "  Another browser must run in this namespace: nsenter -t $$ ${ns[*]} chromium '$url'"
    wait "${pids[1]}" || true
  fi
  exit 0
fi
MIN=30
[[ ${1:-} == --minutes ]] && { MIN=$2; shift 2; }
OUT=${1:-out/console_demo}
scripts/setup.sh
scripts/pyvenv.sh
scripts/console_assets.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc)" --target svoc-plant svoc-rt svoc-fault svoc_lcm_types_py
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
export SVOC_KEY_FILE=${SVOC_KEY_FILE:-$OUT/ops.key}   # the demo's own key (docs/HIL.md "Security")
[[ -f $SVOC_KEY_FILE ]] || build/rt_app/app/svoc-fault keygen "$SVOC_KEY_FILE"
[[ -f $OUT/token ]] || (umask 077; /usr/bin/python3 -c 'import secrets; print(secrets.token_urlsafe(32))' > "$OUT/token")
exec scripts/netns.sh "$0" --inside "$OUT" "$MIN"
