#!/usr/bin/env bash
# Memory soak: lock-step HIL over LCM (svoc-plant + svoc-rt in a private network namespace) for N
# minutes of wall time, sampling svoc-rt's resident size (VmRSS) every 10 s, with full-rate logging
# (svoc-rt --log: every sample's telemetry, ~15 MB/s). Passes if the RSS grew by at most 1 % from the
# first sample after warm-up (30 s) to the end, AND the log holds every sample (no gap in the
# telemetry sequence counters, svoc-log-report --check-only), AND svoc-rt counted no telemetry or log
# loss. The log (~10 GB for 10 minutes) is deleted afterwards.
#   scripts/hil_soak.sh                 # 10 minutes
#   scripts/hil_soak.sh --minutes 2 --build build
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build
MINUTES=10
LIMIT_PCT=1.0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --minutes) MINUTES=$2; shift 2 ;;
    --limit-pct) LIMIT_PCT=$2; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
RT=$BUILD/rt_app/app/svoc-rt
PLANT=$BUILD/plant_hil/app/svoc-plant
[[ -x $RT && -x $PLANT ]] || { echo "build first (missing $RT / $PLANT)" >&2; exit 2; }
SC=scenarios/hil/throughput_10s.toml
STEPS=$((MINUTES * 60 * 30000))  # more samples than the run can reach; it is stopped by time
OUT=$(mktemp -d)
# Command authentication (docs/HIL.md "Security"): a throw-away key for this run.
$BUILD/rt_app/app/svoc-fault keygen "$OUT/ops.key" > /dev/null || { echo "build svoc-fault first" >&2; exit 2; }
export SVOC_KEY_FILE=$OUT/ops.key
scripts/netns.sh sh -c "
  $PLANT -q -s $SC --solver exact --steps $STEPS > $OUT/plant.out 2>&1 &
  PP=\$!
  $RT -q -s $SC --steps $STEPS --log $OUT/soak.lcm > $OUT/rt.out 2>&1 &
  RP=\$!
  sleep 2
  end=\$((\$(date +%s) + $MINUTES * 60))
  while [ \$(date +%s) -lt \$end ] && kill -0 \$RP 2>/dev/null; do
    echo \"\$(date +%s) \$(awk '/VmRSS/ {print \$2}' /proc/\$RP/status)\" >> $OUT/rss.txt
    sleep 10
  done
  kill -INT \$RP \$PP 2>/dev/null; wait
" || true
echo "svoc-rt: $(grep -o 'samples=[0-9]*.*realtime_factor=[0-9.]*' $OUT/rt.out || cat $OUT/rt.out)"
echo "svoc-rt: $(grep -o 'telemetry_dropped=[0-9]*' $OUT/rt.out) $(grep -o 'stalls=[0-9]*' $OUT/rt.out | head -1) $(grep -o 'log_written=.*' $OUT/rt.out)"
echo "log: $(du -h $OUT/soak.lcm | cut -f1)"
log_rc=0
$BUILD/rt_app/app/svoc-log-report --log $OUT/soak.lcm -s $SC --check-only || log_rc=1
grep -q 'telemetry_dropped=0 ' $OUT/rt.out || { echo "FAIL: svoc-rt dropped telemetry"; log_rc=1; }
grep -q 'log_dropped=0 ' $OUT/rt.out || { echo "FAIL: the log lost events"; log_rc=1; }
awk -v lim="$LIMIT_PCT" '
  NR == 1 { t0 = $1 } { t[NR] = $1; r[NR] = $2; if ($2 > mx) mx = $2 }
  END {
    # reference: the first sample at least 30 s in (heap, LCM buffers and queues warmed up)
    ref = 0; for (i = 1; i <= NR; i++) if (t[i] - t0 >= 30) { ref = i; break }
    if (ref == 0) ref = 1
    last = r[NR]; g = (last - r[ref]) * 100.0 / r[ref]
    printf "RSS samples: %d over %d s; first %d KiB, after warm-up %d KiB, last %d KiB, max %d KiB; growth %.3f %% (limit %.1f %%)\n",
           NR, t[NR] - t0, r[1], r[ref], last, mx, g, lim
    exit (g <= lim) ? 0 : 1
  }' "$OUT/rss.txt" && { echo "PASS: RSS growth within ${LIMIT_PCT} %"; rc=0; } || { echo "FAIL: RSS grew more than ${LIMIT_PCT} %"; rc=1; }
rm -rf "$OUT"
((log_rc == 0)) && echo "PASS: every sample logged (no sequence gap), nothing dropped" || rc=1
exit $rc
