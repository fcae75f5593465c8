#!/usr/bin/env bash
# The main job, from a fresh clone on Debian 12 (as root or with sudo):
#   scripts/demo.sh [OUT_DIR]          (default out/demo)
# Installs what it needs, builds, runs the paper's phase-a fault case (Fig. 11) and two-phase fault
# case (Fig. 12) with the S-VOC against the SUNDIALS plant, and writes the metrics and plots.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/demo}
scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc)" --target svoc-sim
mkdir -p "$OUT"
for sc in fig11_fault_a_0p1 fig12_fault_bc_0p1; do
  build/rt_app/app/svoc-sim -s "scenarios/paper/$sc.toml" --controller svoc --solver arkode -o "$OUT/$sc"
  /usr/bin/python3 scripts/plot_run.py "$OUT/$sc" --title "$sc (S-VOC)"
done
/usr/bin/python3 - "$OUT" <<'PY'
import json, sys, os
out = sys.argv[1]
lines = ["# svoc-hil demo: the paper's unbalanced-fault cases (S-VOC, SUNDIALS plant)", ""]
for sc in ["fig11_fault_a_0p1", "fig12_fault_bc_0p1"]:
    m = json.load(open(os.path.join(out, sc, "metrics.json")))
    lines += [f"## {sc}", "", "| window | P a/b/c (W) | Q a/b/c (var) | max I rms a/b/c (A) | f (Hz) |", "|---|---|---|---|---|"]
    for w in m["windows"]:
        f = lambda k, fmt: " / ".join(fmt % w[k][p] for p in "abc")
        lines.append(f"| {w['name']} | {f('p_mean_w','%.0f')} | {f('q_mean_var','%.0f')} | {f('i_rms_max_a','%.2f')} | {w['f_min_hz']:.2f}..{w['f_max_hz']:.2f} |")
    for e in m["events"]:
        rec = " / ".join("not recovered" if e["recovery_s"][p] is None else "%.3f s" % e["recovery_s"][p] for p in "abc")
        lines.append(f"\nevent t = {e['t_s']} s ({e['label']}): P recovery a/b/c: {rec}")
    lines += ["", f"![currents]({sc}/currents.png) ![power]({sc}/power.png) ![voltages]({sc}/voltages.png)", ""]
open(os.path.join(out, "report.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
echo "demo: report in $OUT/report.md (plots and metrics.json beside it)"
