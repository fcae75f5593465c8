#!/usr/bin/env bash
# Wall-clock timing report: cyclictest, then svoc-rt (controller in the loop, loopback front end with
# the exact plant: no transport), same period, priority, CPU and duration, one after the other.
# Prints both wake-up latency distributions side by side and the ratio of their p99 and p99.9.
# Goal: our loop adds <= 10 % over cyclictest. On a non-PREEMPT_RT kernel or a VM the absolute
# numbers say little about a lab target; the ratio says what the loop itself adds.
#   scripts/rt_timing_report.sh [--seconds 10] [--period-us 50] [--priority 80] [--cpu 0] [--build build]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build; SECONDS_RUN=10; PERIOD_US=50; PRIO=80; CPU=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --seconds) SECONDS_RUN=$2; shift 2 ;;
    --period-us) PERIOD_US=$2; shift 2 ;;
    --priority) PRIO=$2; shift 2 ;;
    --cpu) CPU=$2; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
command -v cyclictest >/dev/null || { echo "cyclictest missing: apt-get install rt-tests (scripts/setup.sh)" >&2; exit 2; }
RT=$BUILD/rt_app/app/svoc-rt
[[ -x $RT ]] || { echo "build first (missing $RT)" >&2; exit 2; }
OUT=$(mktemp -d)
STEPS=$((SECONDS_RUN * 1000000 / PERIOD_US))
echo "kernel $(uname -r) ($(grep -qi preempt_rt /sys/kernel/realtime 2>/dev/null && echo PREEMPT_RT || (uname -v | grep -o 'PREEMPT[_A-Z]*' | head -1))), ${SECONDS_RUN} s at ${PERIOD_US} us, SCHED_FIFO ${PRIO}, CPU ${CPU}"
cyclictest -m -p "$PRIO" -i "$PERIOD_US" -a "$CPU" -t 1 -D "${SECONDS_RUN}s" -q -h 10000 > "$OUT/cyclictest.hist" 2>"$OUT/cyclictest.err" \
  || { cat "$OUT/cyclictest.err" >&2; exit 1; }
# Exit 3 = ended with a latched trip (e.g. the overrun policy on a loaded machine): still a timing run.
rc=0
"$RT" -q --frontend loopback --clock wallclock --steps "$STEPS" --priority "$PRIO" --cpus "$CPU" \
  --period-ns $((PERIOD_US * 1000)) --histogram "$OUT/svoc.hist" > "$OUT/svoc.out" 2>&1 || rc=$?
[ "$rc" -eq 0 ] || [ "$rc" -eq 3 ] || { cat "$OUT/svoc.out" >&2; exit 1; }
# Percentiles from a cyclictest-format histogram ("us count" lines; "# ..." comments), in us (bin index).
stats() {
  awk '!/^#/ && NF >= 2 { b[$1 + 0] = $2 + 0; n += $2 }
       /^# Max Latencies/ { mx = $4 + 0 }
       /^# Histogram Overflows/ { ov = $4 + 0; n += ov }
       END { split("0.5 0.99 0.999", q, " ");
             for (j = 1; j <= 3; j++) { acc = 0; p[j] = -1;
               for (i = 0; i < 10000; i++) { acc += b[i]; if (acc >= q[j] * n) { p[j] = i; break } }
               if (p[j] < 0) p[j] = mx }
             printf "%d %d %d %d %d\n", n, p[1], p[2], p[3], mx }' "$1"
}
read -r cn c50 c99 c999 cmax <<< "$(stats "$OUT/cyclictest.hist")"  # no /dev/fd in the VM guest
read -r sn s50 s99 s999 smax <<< "$(stats "$OUT/svoc.hist")"
printf "\n%-22s %12s %12s\n" "wake-up latency (us)" cyclictest svoc-rt
printf "%-22s %12s %12s\n" samples "$cn" "$sn" p50 "$c50" "$s50" p99 "$c99" "$s99" p99.9 "$c999" "$s999" max "$cmax" "$smax"
awk -v a="$c99" -v b="$s99" -v c="$c999" -v d="$s999" 'BEGIN {
  r1 = (a > 0) ? b / a : 0; r2 = (c > 0) ? d / c : 0
  printf "%-22s %25.2f\n%-22s %25.2f\n", "ratio p99 svoc/ct", r1, "ratio p99.9 svoc/ct", r2
  printf "goal: ratio <= 1.10 -> %s\n", (r1 <= 1.10 && r2 <= 1.10) ? "met" : "NOT met" }'
grep -o 'overruns=[0-9]* tripped=[0-9]*' "$OUT/svoc.out" | sed 's/^/svoc-rt: /'
rm -rf "$OUT"
