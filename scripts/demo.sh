#!/usr/bin/env bash
# The main job, from a fresh clone on Debian 12 (as root or with sudo):
#   scripts/demo.sh [OUT_DIR]          (default out/demo)
# The HIL demo: the virtual plant (svoc-plant, SUNDIALS) and the real-time controller (svoc-rt,
# S-VOC) as two processes talking LCM over UDP multicast inside a private network namespace
# (scripts/netns.sh: loopback only, ttl=0), in lock-step on simulated time. It plays the paper's
# phase-a fault case (Fig. 11) and two-phase fault case (Fig. 12), records the LCM logs, and writes
# a report (metrics tables, plots) to OUT_DIR/report.md. It also runs the same cases in the offline
# simulator and says whether the HIL time series equals it.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/demo}
scripts/setup.sh
scripts/pyvenv.sh      # build/venv: PyPI lcm (Python bindings) for reading the logs
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSVOC_WERROR=ON >/dev/null
cmake --build build -j "$(nproc)" --target svoc-plant svoc-rt svoc-fault svoc-log-report svoc-sim svoc_lcm_types_py
B=build
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
# Command authentication (docs/HIL.md "Security"): svoc-rt and svoc-plant refuse to start without a
# key. The demo uses its own in OUT_DIR (made once, mode 0600); an operator keeps theirs in
# ~/.config/svoc-hil/ops.key (`svoc-fault keygen`).
export SVOC_KEY_FILE=${SVOC_KEY_FILE:-$OUT/ops.key}
[[ -f $SVOC_KEY_FILE ]] || $B/rt_app/app/svoc-fault keygen "$SVOC_KEY_FILE"
OPS='udpm://239.255.76.67:7668?ttl=0&recv_buf_size=16777216'
for sc in fig11_fault_a_0p1 fig12_fault_bc_0p1; do
  d="$OUT/$sc"
  rm -rf "$d" && mkdir -p "$d"
  echo "== HIL: $sc (svoc-plant <-> LCM udpm <-> svoc-rt, lock-step) =="
  # lcm-logger records the ops bus (telemetry, status, setpoints) for lcm-logplayer / lcm-spy;
  # svoc-rt --log writes the lossless full-rate log the report is made from.
  scripts/netns.sh sh -c "
    lcm-logger -q -f --lcm-url='$OPS' '$d/ops.lcmlog' & logger=\$!
    sleep 0.3
    $B/plant_hil/app/svoc-plant -q -s scenarios/paper/$sc.toml > '$d/plant.out' 2>&1 & plant=\$!
    $B/rt_app/app/svoc-rt -q -s scenarios/paper/$sc.toml --log '$d/rt.lcmlog' > '$d/rt.out' 2>&1; rc=\$?
    wait \$plant; prc=\$?
    sleep 0.5; kill -INT \$logger; wait \$logger 2>/dev/null
    exit \$((rc | prc))"
  tail -n 1 "$d/plant.out"; tail -n 1 "$d/rt.out"
  # Both logs read back from Python (lcm-gen'erated types): the sequence counters show any loss.
  for lg in rt ops; do
    build/venv/bin/python scripts/lcmlog_summary.py "$d/$lg.lcmlog" --types "$B/lcm_types/python" > "$d/$lg.summary" 2>&1 || true
  done
  $B/rt_app/app/svoc-log-report --log "$d/rt.lcmlog" -s "scenarios/paper/$sc.toml" -o "$d" --label "hil-lcm, arkode"
  /usr/bin/python3 scripts/plot_run.py "$d" --title "$sc (S-VOC, HIL over LCM)"
  $B/rt_app/app/svoc-sim -q -s "scenarios/paper/$sc.toml" --controller svoc --solver arkode -o "$d/offline"
done
/usr/bin/python3 - "$OUT" <<'PY'
import json, sys, os
out = sys.argv[1]
lines = ["# svoc-hil demo: the paper's unbalanced-fault cases in HIL over LCM", "",
         "svoc-plant (SUNDIALS plant + grid emulator) and svoc-rt (S-VOC) as two processes over LCM udpm",
         "in a private network namespace, lock-step at 50 us. Metric definitions: README.md, 'Metrics'.", ""]
def cols(path):
    with open(path) as f:
        return [",".join(l.split(",")[:22]) for l in f]
for sc in ["fig11_fault_a_0p1", "fig12_fault_bc_0p1"]:
    d = os.path.join(out, sc)
    m = json.load(open(os.path.join(d, "metrics.json")))
    same = cols(os.path.join(d, "timeseries.csv")) == cols(os.path.join(d, "offline", "timeseries.csv"))
    lines += [f"## {sc}", "", m.get("file", ""), "",
              f"samples in the HIL log: {m['steps']}; problems: {', '.join(m['messages']) or 'none'}; "
              f"HIL time series {'IDENTICAL to' if same else 'DIFFERENT from'} the offline simulator's "
              "(measurements and one-cycle P/Q/I)", "",
              "| window | P a/b/c (W) | Q a/b/c (var) | max I rms a/b/c (A) | f (Hz) |", "|---|---|---|---|---|"]
    for w in m["windows"]:
        f = lambda k, fmt: " / ".join(fmt % w[k][p] for p in "abc")
        lines.append(f"| {w['name']} | {f('p_mean_w','%.0f')} | {f('q_mean_var','%.0f')} | {f('i_rms_max_a','%.2f')} | {w['f_min_hz']:.2f}..{w['f_max_hz']:.2f} |")
    lines.append("")
    for e in m["events"]:
        rec = " / ".join("not recovered" if e["recovery_s"][p] is None else "%.3f s" % e["recovery_s"][p] for p in "abc")
        lines.append(f"* event t = {e['t_s']} s ({e['label']}): P recovery a/b/c: {rec}")
    for lg, what in [("rt", "svoc-rt --log (lossless)"), ("ops", "lcm-logger on the ops bus over udpm")]:
        with open(os.path.join(d, lg + ".summary")) as f:
            lines.append(f"* {what}: " + f.read().strip().replace(d + "/", ""))
    lines += ["", f"![currents]({sc}/currents.png)", f"![power]({sc}/power.png)", f"![voltages]({sc}/voltages.png)", "",
              f"Logs: `{sc}/rt.lcmlog` (svoc-rt, full rate), `{sc}/ops.lcmlog` (lcm-logger, ops bus; replay with lcm-logplayer).", ""]
open(os.path.join(out, "report.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
echo "demo: report in $OUT/report.md (plots, metrics.json and LCM logs beside it)"
