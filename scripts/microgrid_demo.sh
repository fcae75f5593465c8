#!/usr/bin/env bash
# The microgrid as HIL: one svoc-plant (the N-branch network, its breaker and sync-check relay) and N
# svoc-rt processes (svoc-rt --inverter k, each on its own LCM channels SVOC_MEAS_k / SVOC_CMD_k / ...)
# in lock-step over LCM udpm in a private network namespace (scripts/netns.sh).
#   scripts/microgrid_demo.sh [OUT_DIR] [--scenario FILE ...] [--runs N] [--no-throughput]
#                             [--placement "default free"] [--build DIR]
# (default OUT_DIR out/microgrid_demo; scenarios island_two_equal and grid_loss_reconnect; 3 runs)
# Per scenario: the HIL run (every svoc-rt's lossless --log), svoc-log-report --inverter k per
# inverter (timeseries.csv, metrics.json, plots by scripts/plot_run.py), the same scenario in process
# (svoc-sim --inverter-timeseries: inverter_k.csv in the same format) and the check that every
# inverter's HIL time series equals the in-process one; then the lock-step throughput for N = 1, 2, 4
# (scenarios/hil/microgrid_throughput_N.toml, median of --runs) next to the single-inverter HIL
# (scenarios/hil/throughput_10s.toml over the same 2 s), placements default ([rt] / [hil]: lock-step
# all on CPU 0) and free (no pinning). Writes OUT_DIR/report.md. Exit 0 only if every run ended ok, every verdict passed and
# every time series is identical; otherwise 1, naming what failed.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=out/microgrid_demo
BUILD=build
RUNS=3
THROUGHPUT=1
PLACEMENTS="default free"
SCENARIOS=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scenario) SCENARIOS+=("$2"); shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --no-throughput) THROUGHPUT=0; shift ;;
    --placement) PLACEMENTS=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    -*) echo "unknown option $1" >&2; exit 2 ;;
    *) OUT=$1; shift ;;
  esac
done
((${#SCENARIOS[@]})) || SCENARIOS=(scenarios/microgrid/island_two_equal.toml scenarios/microgrid/grid_loss_reconnect.toml)
[[ $RUNS =~ ^[1-9][0-9]*$ ]] || { echo "--runs: a count >= 1" >&2; exit 2; }
RT=$BUILD/rt_app/app/svoc-rt
PLANT=$BUILD/plant_hil/app/svoc-plant
SIM=$BUILD/rt_app/app/svoc-sim
REPORT=$BUILD/rt_app/app/svoc-log-report
FAULT=$BUILD/rt_app/app/svoc-fault
for b in "$RT" "$PLANT" "$SIM" "$REPORT" "$FAULT"; do
  [[ -x $b ]] || { echo "build first: cmake --build $BUILD --target svoc-plant svoc-rt svoc-sim svoc-log-report svoc-fault (missing $b)" >&2; exit 2; }
done
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
export SVOC_KEY_FILE=${SVOC_KEY_FILE:-$OUT/ops.key}
[[ -f $SVOC_KEY_FILE ]] || $FAULT keygen "$SVOC_KEY_FILE" > /dev/null
FAILED=()
inverters() { grep -c '^\[\[microgrid.inverter\]\]' "$1"; }

# One HIL run of scenario $1 with N = $2 inverter processes into folder $3: every svoc-rt with --log
# unless $5 = 0; more arguments for svoc-rt in $4, for svoc-plant in $6.
hil_run() {
  local sc=$1 n=$2 d=$3 rt_extra=${4:-} logs=${5:-1} plant_extra=${6:-} cmd="" waits="" k
  for ((k = 1; k <= n; k++)); do
    local lg=""
    ((logs)) && lg="--log '$d/rt_$k.lcmlog'"
    cmd+="$RT -q -s '$sc' --inverter $k $lg $rt_extra > '$d/rt_$k.out' 2>&1 & r$k=\$!; "
    waits+="wait \$r$k || rc=1; "
  done
  scripts/netns.sh sh -c "$PLANT -q -s '$sc' $plant_extra > '$d/plant.out' 2>&1 & p=\$!; $cmd rc=0; $waits wait \$p || rc=1; exit \$rc"
}

REPORT_MD=()
for sc in "${SCENARIOS[@]}"; do
  name=$(basename "$sc" .toml)
  n=$(inverters "$sc")
  d=$OUT/$name
  rm -rf "$d" && mkdir -p "$d"
  echo "== HIL: $name ($n x svoc-rt <-> LCM udpm <-> svoc-plant, lock-step) =="
  ok_run=1
  hil_run "$sc" "$n" "$d" || { ok_run=0; FAILED+=("$name: the HIL run failed (see $d/*.out)"); }
  grep -E '^svoc-plant: (summary|inverter [0-9]+ command latency)' "$d/plant.out" || true
  for ((k = 1; k <= n; k++)); do grep '^svoc-rt: summary' "$d/rt_$k.out" | cut -c1-140 || true; done
  echo "== in process: svoc-sim =="
  src=0
  $SIM -q -s "$sc" --solver arkode --inverter-timeseries -o "$d/offline" || src=$?
  ((src == 0)) || FAILED+=("$name: svoc-sim's verdict failed or the run did not complete (exit $src)")
  identical=()
  for ((k = 1; k <= n; k++)); do
    rrc=0
    $REPORT --log "$d/rt_$k.lcmlog" -s "$sc" --inverter "$k" -o "$d/inverter_$k" --label "hil-lcm, arkode, inverter $k" || rrc=$?
    ((rrc == 0)) || FAILED+=("$name: inverter $k: svoc-log-report exit $rrc (verdict failed or log incomplete)")
    /usr/bin/python3 scripts/plot_run.py "$d/inverter_$k" --title "$name: inverter $k (S-VOC, HIL over LCM)" || FAILED+=("$name: inverter $k: plots")
    if cmp -s "$d/inverter_$k/timeseries.csv" "$d/offline/inverter_$k.csv"; then
      identical+=("inverter $k: IDENTICAL")
    else
      identical+=("inverter $k: DIFFERENT")
      FAILED+=("$name: inverter $k: the HIL time series differs from the in-process one")
    fi
  done
  REPORT_MD+=("$name|$n|$ok_run|${identical[*]}")
done

# Throughput: steps/s of the lock-step loop (the plant's count over its wall time, from its summary).
THR=()
if ((THROUGHPUT)); then
  median() { printf "%s\n" "$@" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
  tdir=$OUT/throughput
  rm -rf "$tdir" && mkdir -p "$tdir"
  # Placements: default ([rt] / [hil]: lock-step, every process on CPU 0, SCHED_OTHER) and free (no
  # pinning: the scheduler spreads the N + 1 processes over the cores).
  place_args() {  # placement -> RT_P, PLANT_P
    case "$1" in
      default) RT_P=""; PLANT_P="" ;;
      free) RT_P="--cpus none --io-cpus none"; PLANT_P="--cpus none" ;;
    esac
  }
  one_single() {
    scripts/netns.sh sh -c "$PLANT -q -s scenarios/hil/throughput_10s.toml --steps 40000 $PLANT_P > '$tdir/plant.out' 2>&1 & p=\$!; \
      $RT -q -s scenarios/hil/throughput_10s.toml --steps 40000 $RT_P > '$tdir/rt.out' 2>&1; rc=\$?; wait \$p || rc=1; exit \$rc" \
      || { echo 0; return; }
    sed -nE 's/^svoc-plant: summary .*steps_per_s=([0-9]+).*/\1/p' "$tdir/plant.out"
  }
  one_mg() {
    hil_run "scenarios/hil/microgrid_throughput_$1.toml" "$1" "$tdir" "$RT_P" 0 "$PLANT_P" > /dev/null || { echo 0; return; }
    sed -nE 's/^svoc-plant: summary .*steps_per_s=([0-9]+).*/\1/p' "$tdir/plant.out"
  }
  for pl in $PLACEMENTS; do
    place_args "$pl"
    for what in single 1 2 4; do
      vals=()
      for ((i = 0; i < RUNS; i++)); do
        if [[ $what == single ]]; then vals+=("$(one_single)"); else vals+=("$(one_mg "$what")"); fi
      done
      med=$(median "${vals[@]}")
      [[ $med -gt 0 ]] || FAILED+=("throughput $what ($pl): a run failed")
      THR+=("$pl|$what|${vals[*]}|$med")
      echo "throughput $pl $what: runs ${vals[*]} steps/s, median $med"
    done
  done
fi

/usr/bin/python3 - "$OUT" "${#FAILED[@]}" "${REPORT_MD[@]}" "--" "${THR[@]}" "--" "${FAILED[@]}" <<'PY'
import json, os, re, sys
out, nfail = sys.argv[1], int(sys.argv[2])
rest = sys.argv[3:]
i = rest.index("--"); runs = rest[:i]; rest = rest[i + 1:]
i = rest.index("--"); thr = rest[:i]; failed = rest[i + 1:]
L = ["# svoc-hil: the microgrid in HIL over LCM", "",
     "One svoc-plant (the N-branch network, breaker, sync-check relay) and N svoc-rt processes (one per inverter,",
     "each on its own LCM channels) in lock-step at 50 us in a private network namespace. Bus values: svoc-sim's run of",
     "the same scenario (identical to the HIL run, see the time-series check); per inverter: svoc-log-report of its log.", ""]
for r in runs:
    name, n, ok_run, ident = r.split("|")
    d = os.path.join(out, name)
    L += [f"## {name} ({n} inverter{'s' if n != '1' else ''})", ""]
    L.append(f"HIL run: {'ok' if ok_run == '1' else 'FAILED'}; time series HIL vs in process: {ident}")
    L.append("")
    # svoc-plant's command latency per inverter: measurement k published for it -> its command for k received.
    lat = []
    try:
        for line in open(os.path.join(d, "plant.out")):
            mm = re.match(r"svoc-plant: inverter (\d+) command latency .* n=(\d+) p50=(\S+) p99=(\S+) p999=(\S+) max=(\S+) us", line)
            if mm:
                lat.append(mm.groups())
    except OSError:
        pass
    if lat:
        L += ["Command latency of the lock-step loop (svoc-plant: inverter k's measurement published -> its command received, us):", "",
              "| inverter | samples | p50 | p99 | p99.9 | max |", "|---|---|---|---|---|---|"]
        L += [f"| {k} | {n_} | {p50} | {p99} | {p999} | {mx} |" for k, n_, p50, p99, p999, mx in lat]
        L.append("")
    try:
        m = json.load(open(os.path.join(d, "offline", "metrics.json")))
        L.append(m.get("description", "") or m.get("file", ""))
        L += ["", f"verdict (in process): {'passed' if m.get('ok') else 'FAILED'}; failures: {'; '.join(m.get('failures', [])) or 'none'}", ""]
        L += ["| window | V rms a/b/c (V) | f (Hz) | breaker closed | P share err (%) | Q share err (%) |", "|---|---|---|---|---|---|"]
        for w in m["bus"]["windows"]:
            v = " / ".join("%.1f" % w["v_rms_mean_v"][p] for p in "abc")
            L.append(f"| {w['name']} | {v} | {w['f_min_hz']:.3f}..{w['f_max_hz']:.3f} | {w['breaker_closed_fraction']:.2f} | "
                     f"{' / '.join('%.1f' % x for x in w['p_share_err_pct'])} | {' / '.join('%.1f' % x for x in w['q_share_err_pct'])} |")
        for b in m["bus"]["breaker"]:
            L.append(f"* breaker {b['action']} at t = {b['t_s']} s: {b['outcome']} at {b['t_done_s']:.4f} s ({b['detail']}); "
                     f"peak current after: {' / '.join('%.2f A' % x for x in b['i_peak_after_a'])}")
        L.append("")
    except (OSError, KeyError, ValueError) as e:
        L += [f"(no in-process metrics: {e})", ""]
    for k in range(1, int(n) + 1):
        try:
            mi = json.load(open(os.path.join(d, f"inverter_{k}", "metrics.json")))
            vs = ", ".join(f"{v.get('label', v.get('name', '?'))}: {'pass' if v.get('pass', v.get('ok')) else 'FAIL'}" for v in mi.get("verdicts", []))
            L.append(f"* inverter {k} (HIL log): {mi['steps']} samples, {'passed' if mi.get('ok') else 'FAILED'}; verdicts: {vs or 'none'}")
        except (OSError, KeyError, ValueError) as e:
            L.append(f"* inverter {k}: no HIL metrics ({e})")
        L.append(f"  ![currents]({name}/inverter_{k}/currents.png) ![power]({name}/inverter_{k}/power.png) ![voltages]({name}/inverter_{k}/voltages.png)")
    L.append("")
if thr:
    L += ["## Lock-step throughput", "", "steps/s of the plant (summary line), 2 s of simulated time per run (default: every process on CPU 0; free: no pinning).", "",
          "| placement | processes | runs (steps/s) | median | x real time |", "|---|---|---|---|---|"]
    for t in thr:
        pl, what, vals, med = t.split("|")
        label = "single-inverter HIL (1 svoc-rt, throughput_10s)" if what == "single" else f"microgrid, {what} svoc-rt"
        L.append(f"| {pl} | {label} | {vals} | {med} | {int(med) * 50e-6:.2f}x |")
    L.append("")
L += ["## Result", "", "ALL OK" if not failed else "FAILED:"] + [f"* {f}" for f in failed]
open(os.path.join(out, "report.md"), "w").write("\n".join(L) + "\n")
print("\n".join(L))
PY
echo "microgrid demo: report in $OUT/report.md"
if ((${#FAILED[@]})); then
  printf 'microgrid demo FAILED: %s\n' "${FAILED[@]}" >&2
  exit 1
fi
