#!/usr/bin/env bash
# Lock-step HIL throughput over LCM udpm: svoc-plant and svoc-rt as two processes in a private
# network namespace, a 10 s scenario, median of N runs; prints steps/s and the real-time factor
# (>= 1.0x = >= 20000 steps/s at Ts = 50 us), and beside it, alternating run for run on the same
# cores, a plain LCM ping-pong (tests/system/bench_lcm_pingpong.cpp) and the ratio HIL / ping-pong.
#   scripts/hil_throughput.sh                          # default placement (config/svoc.toml), both solvers
#   scripts/hil_throughput.sh --placement all          # compare process placements
#   scripts/hil_throughput.sh --solver exact --runs 5 --build build
#   scripts/hil_throughput.sh --lcm-io "thread inline"  # svoc-rt's LCM I/O ([rt] lcm_io) compared
#   scripts/hil_throughput.sh --latency                 # + wall clock: the plant's measurement-to-command
#                                                       #   latency beside the ping-pong's round trip
# Placements (svoc-rt loop thread, its LCM I/O thread, svoc-plant):
#   default      as configured in [rt] / [hil] (lock-step: all on CPU 0, SCHED_OTHER)
#   same-fifo    all on CPU 0, SCHED_FIFO 80
#   same-other   all on CPU 0, SCHED_OTHER
#   split-fifo   svoc-rt (loop + I/O) on CPU 0, svoc-plant on CPU 1, SCHED_FIFO 80
#   loop-alone   loop on CPU 1, I/O thread + svoc-plant on CPU 0, SCHED_FIFO 80
#   free-fifo    no pinning, SCHED_FIFO 80
#   free-other   no pinning, SCHED_OTHER (what an unconfigured machine does)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build
RUNS=3
SOLVERS="arkode exact"
PLACEMENTS=default
LCM_IOS=auto
LATENCY=0
SCENARIO=scenarios/hil/throughput_10s.toml
FULL=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --solver) SOLVERS=$2; shift 2 ;;
    --placement) PLACEMENTS=$2; shift 2 ;;
    --lcm-io) LCM_IOS=$2; shift 2 ;;
    --latency) LATENCY=1; shift ;;
    --scenario) SCENARIO=$2; shift 2 ;;
    --no-full-telemetry) FULL=0; shift ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
[[ "$PLACEMENTS" == all ]] && PLACEMENTS="same-fifo same-other split-fifo loop-alone free-fifo free-other"
PP_COUNT=50000
RT=$BUILD/rt_app/app/svoc-rt
PINGPONG=$BUILD/tests/system/bench_lcm_pingpong
PLANT=$BUILD/plant_hil/app/svoc-plant
[[ -x $RT && -x $PLANT && -x $PINGPONG ]] || { echo "build first: cmake --build $BUILD (missing $RT / $PLANT / $PINGPONG)" >&2; exit 2; }
# Command authentication (docs/HIL.md "Security"): a throw-away key for this run.
KEYDIR=$(mktemp -d)
trap 'rm -rf "$KEYDIR"' EXIT
$BUILD/rt_app/app/svoc-fault keygen "$KEYDIR/ops.key" > /dev/null || { echo "build svoc-fault first" >&2; exit 2; }
export SVOC_KEY_FILE=$KEYDIR/ops.key

placement_args() {  # -> RT_ARGS, PLANT_ARGS
  case "$1" in
    default) RT_ARGS=""; PLANT_ARGS="" ;;
    same-fifo) RT_ARGS="--cpus 0 --io-cpus 0 --priority 80 --io-priority 80"; PLANT_ARGS="--cpus 0 --priority 80" ;;
    same-other) RT_ARGS="--cpus 0 --io-cpus 0 --priority 0 --io-priority 0"; PLANT_ARGS="--cpus 0 --priority 0" ;;
    split-fifo) RT_ARGS="--cpus 0 --io-cpus 0 --priority 80 --io-priority 80"; PLANT_ARGS="--cpus 1 --priority 80" ;;
    loop-alone) RT_ARGS="--cpus 1 --io-cpus 0 --priority 80 --io-priority 80"; PLANT_ARGS="--cpus 0 --priority 80" ;;
    free-fifo) RT_ARGS="--cpus none --io-cpus none --priority 80 --io-priority 80"; PLANT_ARGS="--cpus none --priority 80" ;;
    free-other) RT_ARGS="--cpus none --io-cpus none --priority 0 --io-priority 0"; PLANT_ARGS="--cpus none --priority 0" ;;
    *) echo "unknown placement $1" >&2; exit 2 ;;
  esac
  ((FULL)) || RT_ARGS="$RT_ARGS --no-full-telemetry"
}

one_run() {  # solver lcm_io -> prints "steps_per_s realtime_factor"
  local out
  out=$(scripts/netns.sh sh -c "$PLANT -q -s $SCENARIO --solver $1 $PLANT_ARGS & \
        $RT -q -s $SCENARIO $RT_ARGS --lcm-io $2; rc=\$?; wait; exit \$rc" 2>&1) || { echo "run failed: $out" >&2; echo "0 0"; return; }
  local line
  line=$(grep '^svoc-rt: summary' <<<"$out")
  echo "$(sed -E 's/.*steps_per_s=([0-9]+).*/\1/' <<<"$line") $(sed -E 's/.*realtime_factor=([0-9.]+).*/\1/' <<<"$line")"
}

# The transport's own speed on the same cores, alternating with the HIL runs (A B A B): a plain LCM
# udpm ping-pong between two processes with the HIL's messages (tests/system/bench_lcm_pingpong.cpp).
pingpong_args() {  # placement -> PP_ARGS (both ends where svoc-rt's loop and svoc-plant sit)
  case "$1" in
    default|same-fifo|same-other) PP_ARGS="--cpu 0" ;;
    split-fifo) PP_ARGS="--cpu 0 --echo-cpu 1" ;;
    loop-alone) PP_ARGS="--cpu 1 --echo-cpu 0" ;;
    *) PP_ARGS="--cpu none" ;;
  esac
}
pingpong_run() {  # path (lcm | raw) -> round trips/s
  local out
  out=$(scripts/netns.sh "$PINGPONG" --count "$PP_COUNT" --path "$1" $PP_ARGS 2>&1) || { echo "ping-pong failed: $out" >&2; echo 0; return; }
  sed -E 's/.*round_trips_per_s=([0-9]+).*/\1/' <<<"$out"
}
median() { printf "%s\n" "$@" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {if (b > 0) printf "%.2f", a / b; else print "n/a"}'; }  # a / b, 2 decimals

# Columns: the HIL's steps/s (runs, median, x real time); the ping-pongs' round trips/s (medians):
# LCM's own receive path ("lcm pp", the reference) and the project's ("raw pp", the transport's
# floor: one wake-up per direction); the HIL's median over each.
printf "%-10s %-6s %-6s %-20s %7s %6s | %7s %7s | %7s %7s\n" placement solver lcm_io "HIL runs (steps/s)" median \
  "x real" "lcm pp" "raw pp" "HIL/lcm" "HIL/raw"
for pl in $PLACEMENTS; do
  placement_args "$pl"
  pingpong_args "$pl"
  for s in $SOLVERS; do
   for io in $LCM_IOS; do
    vals=()
    lpp=()
    rpp=()
    for ((i = 0; i < RUNS; i++)); do
      lpp+=("$(pingpong_run lcm)")
      read -r sps _ < <(one_run "$s" "$io")
      vals+=("$sps")
      rpp+=("$(pingpong_run raw)")
    done
    med=$(median "${vals[@]}")
    lmed=$(median "${lpp[@]}")
    rmed=$(median "${rpp[@]}")
    rtf=$(awk -v m="$med" 'BEGIN {printf "%.2f", m * 50e-6}')
    printf "%-10s %-6s %-6s %-20s %7s %5sx | %7s %7s | %7s %7s\n" "$pl" "$s" "$io" "${vals[*]}" "$med" "$rtf" "$lmed" \
      "$rmed" "$(ratio "$med" "$lmed")" "$(ratio "$med" "$rmed")"
   done
  done
done

((LATENCY)) || exit 0
# Wall clock (the plant steps every 50 us whether or not the command came): the latency from a
# measurement's publication to its command's arrival as svoc-plant sees it, next to the ping-pong's
# round trip on the same cores. On a machine without PREEMPT_RT / isolated cores the p99 is far
# beyond the 50 us budget and svoc-rt trips on its measurement watchdog: that is the figure.
echo
echo "wall clock, 2 s, default placement: latency in us (p50 p99 p99.9 max)"
for io in $LCM_IOS; do
  out=$(scripts/netns.sh sh -c "$PLANT -q -s $SCENARIO --solver exact --clock wallclock --steps 40000 & \
        $RT -q -s $SCENARIO --clock wallclock --steps 40000 --lcm-io $io; wait" 2>&1 || true)
  grep -q "command latency" <<<"$out" || { echo "  HIL (lcm_io $io) failed: $(tail -1 <<<"$out")"; continue; }
  sed -nE "s/^svoc-plant: command latency.* n=([0-9]+) p50=([0-9.]+) p99=([0-9.]+) p999=([0-9.]+) max=([0-9.]+).*/  HIL measurement->command (lcm_io $io): \2 \3 \4 \5 (n=\1)/p" <<<"$out"
done
for path in lcm raw; do
  out=$(scripts/netns.sh "$PINGPONG" --count 40000 --path $path --cpu 0 2>&1 || true)
  grep -q rtt_us <<<"$out" || { echo "  ping-pong ($path) failed: $(tail -1 <<<"$out")"; continue; }
  sed -nE "s/.*rtt_us p50=([0-9.]+) p99=([0-9.]+) p999=([0-9.]+) max=([0-9.]+).*/  ping-pong round trip ($path): \1 \2 \3 \4/p" <<<"$out"
done
