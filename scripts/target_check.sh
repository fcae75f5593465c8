#!/usr/bin/env bash
# What a PREEMPT_RT engineer checks before trusting a 50 us loop on the lab target. Each line:
# OK / WARN, what was found, and the recommended setting. Read-only (changes nothing).
#   scripts/target_check.sh [--cpu 3] [--seconds 10]   (the loop's CPU; cyclictest duration)
set -uo pipefail
CPU=""; SECS=10
while [[ $# -gt 0 ]]; do
  case "$1" in
    --cpu) CPU=$2; shift 2 ;;
    --seconds) SECS=$2; shift 2 ;;
    -h|--help) sed -n '2,4p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
ok() { printf "OK    %-22s %s\n" "$1" "$2"; }
warn() { printf "WARN  %-22s %s\n      %-22s recommended: %s\n" "$1" "$2" "" "$3"; }
cmdline=$(cat /proc/cmdline)

# Kernel preemption model
if [[ "$(cat /sys/kernel/realtime 2>/dev/null)" == 1 ]] || uname -v | grep -q PREEMPT_RT; then
  ok kernel "$(uname -r) is PREEMPT_RT"
else
  warn kernel "$(uname -r): $(uname -v | grep -o 'PREEMPT[_A-Z]*' | head -1) (not PREEMPT_RT)" \
       "a PREEMPT_RT kernel (Debian: linux-image-rt-amd64)"
fi
# Isolated CPUs
iso=$(cat /sys/devices/system/cpu/isolated 2>/dev/null)
[[ -n "$iso" ]] && ok isolcpus "isolated: $iso" || warn isolcpus "no isolated CPUs" "isolcpus=N nohz_full=N rcu_nocbs=N for the loop's CPU"
[[ -z "$CPU" && -n "$iso" ]] && CPU=${iso%%[,-]*}
[[ -z "$CPU" ]] && CPU=$(( $(nproc) - 1 ))
grep -q "nohz_full=" <<<"$cmdline" && ok nohz_full "$(grep -o 'nohz_full=[^ ]*' <<<"$cmdline")" \
  || warn nohz_full "not set" "nohz_full=$CPU (no scheduler tick on the loop's CPU)"
# IRQ affinity: IRQs allowed on the loop's CPU
n_irq=0
for f in /proc/irq/*/smp_affinity_list; do
  l=$(cat "$f" 2>/dev/null) || continue
  python3 - "$l" "$CPU" >/dev/null 2>&1 <<'PY' && n_irq=$((n_irq + 1))
import sys
cpus=set()
for part in sys.argv[1].split(','):
    a,_,b=part.partition('-'); cpus.update(range(int(a), int(b or a)+1))
sys.exit(0 if int(sys.argv[2]) in cpus else 1)
PY
done
((n_irq == 0)) && ok irq-affinity "no IRQ may run on CPU $CPU" \
  || warn irq-affinity "$n_irq IRQs may run on CPU $CPU" "echo <other cpus> > /proc/irq/*/smp_affinity_list (irqaffinity= on the cmdline); stop irqbalance"
# CPU frequency governor
gov=$(cat /sys/devices/system/cpu/cpu"$CPU"/cpufreq/scaling_governor 2>/dev/null || echo "n/a (no cpufreq)")
[[ "$gov" == performance || "$gov" == n/a* ]] && ok governor "$gov" || warn governor "$gov" "performance (cpupower frequency-set -g performance)"
# Idle states
deep=0
for s in /sys/devices/system/cpu/cpu"$CPU"/cpuidle/state*; do
  [[ -d $s ]] || continue
  lat=$(cat "$s/latency"); dis=$(cat "$s/disable")
  ((lat > 10 && dis == 0)) && deep=$((deep + 1))
done
((deep == 0)) && ok idle-states "no idle state with exit latency > 10 us enabled on CPU $CPU" \
  || warn idle-states "$deep deep idle states enabled on CPU $CPU" "disable them (cpupower idle-set -D 10, or idle=poll / processor.max_cstate=1 on the cmdline)"
# RT throttling
rt=$(cat /proc/sys/kernel/sched_rt_runtime_us)
[[ "$rt" == -1 ]] && ok rt-throttling "sched_rt_runtime_us = -1" \
  || warn rt-throttling "sched_rt_runtime_us = $rt (a FIFO thread busy for a whole second is stopped for $(( (1000000 - rt) / 1000 )) ms)" \
       "keep 950000 while developing (it saves a hung loop); -1 on a target whose loop sleeps every period"
# Limits for the service user
ok limits "RLIMIT_RTPRIO $(ulimit -r), RLIMIT_MEMLOCK $(ulimit -l) (svoc-rt.service sets LimitRTPRIO=80, LimitMEMLOCK=infinity)"
# Short cyclictest at the loop's period
if command -v cyclictest >/dev/null; then
  out=$(cyclictest -m -p 80 -i 50 -a "$CPU" -t 1 -D "${SECS}s" -q -h 10000 2>&1 | awk '
    !/^#/ && NF >= 2 { b[$1+0] = $2; n += $2 } /^# Max Latencies/ { mx = $4 + 0 }
    END { acc = 0; for (i = 0; i < 10000; i++) { acc += b[i]; if (!p99 && acc >= 0.99 * n) p99 = i; if (!p999 && acc >= 0.999 * n) p999 = i }
          printf "%d %d %d", p99, p999, mx }')
  read -r p99 p999 mx <<<"$out"
  msg="cyclictest 50 us, FIFO 80, CPU $CPU, ${SECS} s: p99 ${p99} us, p99.9 ${p999} us, max ${mx} us"
  ((mx < 25)) && ok cyclictest "$msg" || warn cyclictest "$msg" "max < 25 us (half the 50 us period leaves the controller 25 us)"
else
  warn cyclictest "not installed" "apt-get install rt-tests"
fi
