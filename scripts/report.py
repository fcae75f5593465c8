#!/usr/bin/python3
"""Runs the paper's scenario set with the three controllers and writes a Markdown report.

    /usr/bin/python3 scripts/report.py --sim build/rt_app/app/svoc-sim [OUT_DIR]

For every scenario in scenarios/paper/ and every controller (svoc, svoc-noest, baseline) it runs
svoc-sim on the ARKODE plant (--solver arkode), 2 runs in parallel, into
OUT_DIR/<controller>/<scenario>/ (timeseries.csv, metrics.json), draws the run's figures with
scripts/plot_run.py, draws one comparison figure per fault scenario (the three controllers' per-phase
P and one-cycle rms current, OUT_DIR/compare/<scenario>.png), and writes OUT_DIR/summary.md:
metric tables, recovery times, the figures, and "Paper claims vs measured": the verdicts svoc-sim
computed from each scenario's [acceptance] table (metrics.json "verdicts"; this script holds no
threshold of its own, it only renders them).
The format is described in docs/REPORT_FORMAT.md. Needs Debian's python3-matplotlib and numpy.
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import subprocess
import sys
import time
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONTROLLERS = []  # from svoc-sim --list-names (rt_app/common/names.hpp): the one table of names
PH = "abc"
COLORS = {"a": "tab:red", "b": "tab:orange", "c": "tab:blue"}

def list_names(sim):
    """{"controllers": [...], "solvers": [...]} as svoc-sim prints them (--list-names)."""
    r = subprocess.run([sim, "--list-names"], capture_output=True, text=True, check=False)
    if r.returncode != 0:
        sys.exit("report.py: %s --list-names failed (exit %d): %s" % (sim, r.returncode, r.stderr.strip()))
    out = {}
    for line in r.stdout.splitlines():
        words = line.split()
        if words:
            out[words[0]] = words[1:]
    if not out.get("controllers") or not out.get("solvers"):
        sys.exit("report.py: %s --list-names printed no controller / solver names" % sim)
    return out


def load_json(path):
    with open(path) as f:
        return json.load(f)


def load_csv(path, cols):
    with open(path) as f:
        names = f.readline().strip().split(",")
    idx = [names.index(c) for c in cols]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=idx, ndmin=2)
    return {c: data[:, k] for k, c in enumerate(cols)}


def scenario_info(path):
    with open(path, "rb") as f:
        t = tomllib.load(f)
    info = {"file": path, "name": t["name"], "description": t.get("description", ""),
            "duration_s": t["duration_s"], "windows": [w["name"] for w in t.get("window", [])],
            "affected": set(), "min_residual": 1.0, "setpoints": t.get("setpoint", [])}
    for g in t.get("grid", []):
        if "residual_pu" in g:
            info["affected"] |= set(g["phases"])
            info["min_residual"] = min(info["min_residual"], g["residual_pu"])
    wn = set(info["windows"])
    if "fault" in wn:
        info["kind"] = "fault"
    elif "sag" in wn:
        info["kind"] = "sag"
    elif info["setpoints"]:
        info["kind"] = "step"
    else:
        info["kind"] = "other"
    return info


# ---- running -----------------------------------------------------------------------------------
def run_one(sim, solver, controller, sc, out_dir, decimate, extra):
    d = os.path.join(out_dir, controller, sc["name"])
    os.makedirs(d, exist_ok=True)
    cmd = [sim, "-s", sc["file"], "--controller", controller, "--solver", solver, "-o", d, "-q"]
    if decimate > 1:
        cmd += ["--decimate", str(decimate)]
    cmd += extra
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    t_sim = time.monotonic() - t0
    log = r.stdout + r.stderr
    # svoc-sim: 0 passed, 3 ran but failed its acceptance (reported, not an error of the report)
    if r.returncode not in (0, 3) or not os.path.exists(os.path.join(d, "metrics.json")):
        return controller, sc["name"], False, "svoc-sim failed (rc %d): %s" % (r.returncode, log.strip())
    title = "%s - controller %s (%s plant)" % (sc["name"], controller, solver)
    p = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "plot_run.py"), d, "--title", title],
                       capture_output=True, text=True)
    if p.returncode != 0:
        return controller, sc["name"], False, "plot_run.py failed: " + (p.stdout + p.stderr).strip()
    p = subprocess.run([sys.executable, os.path.abspath(__file__), "--voltage-rms-figure", d, "--title", title],
                       capture_output=True, text=True)
    if p.returncode != 0:
        return controller, sc["name"], False, "voltages_rms.png failed: " + (p.stdout + p.stderr).strip()
    msg = "sim %.1f s, plots %.1f s" % (t_sim, time.monotonic() - t0 - t_sim)
    return controller, sc["name"], True, msg + ("" if r.returncode == 0 else "; acceptance failed (see the verdicts)")


def voltage_rms_figure(d_out, title):
    """OUT/<controller>/<scenario>/voltages_rms.png: one-cycle rms of v_pcc and v_grid per phase (the
    instantaneous voltages.png of plot_run.py is a solid band over a whole run; sags do not show)."""
    cols = ["t_s"] + ["v_pcc_" + x for x in PH] + ["v_grid_" + x for x in PH]
    d = load_csv(os.path.join(d_out, "timeseries.csv"), cols)
    t = d["t_s"]
    n = max(1, int(round(0.02 / float(np.median(np.diff(t)))))) if len(t) > 1 else 1
    evs = load_json(os.path.join(d_out, "metrics.json")).get("events", [])
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for k, (key, lab) in enumerate([("v_pcc_", "PCC voltage"), ("v_grid_", "grid-emulator source voltage")]):
        for x in PH:
            c = np.concatenate([[0.0], np.cumsum(d[key + x] ** 2)])
            rms = np.sqrt(np.maximum(c[n:] - c[:-n], 0) / n)
            ax[k].plot(t[n - 1:], rms, color=COLORS[x], lw=1.0, label="phase " + x)
        ax[k].set_ylabel(lab + "\none-cycle rms (V)")
        ax[k].axhline(50.0, color="k", lw=0.6, ls=":", label="50 V nominal")
        for e in evs:
            ax[k].axvline(e["t_s"], color="0.6", lw=0.8, ls="--")
        ax[k].grid(alpha=0.3)
        ax[k].legend(loc="lower left", fontsize=8, ncol=4)
    ax[1].set_xlabel("time (s)")
    evtxt = ", ".join("%.2f s %s" % (e["t_s"], e["label"]) for e in evs)
    fig.suptitle(title + ": voltage magnitudes" + ("\n(dashed: " + evtxt + ")" if evtxt else ""), fontsize=11)
    fig.tight_layout()
    fig.savefig(os.path.join(d_out, "voltages_rms.png"), dpi=110)
    plt.close(fig)


# ---- measurements from the time series (reported, not judged) -----------------------------------
def step_shape(csv, t_step, p0, p1):
    """Per phase: time to 63 % of the step (tau) and the fraction of the step reached at 2 tau and 3 tau
    (a first-order lag: 86 % and 95 %)."""
    d = load_csv(csv, ["t_s", "p_a", "p_b", "p_c"])
    t = d["t_s"]
    m = t >= t_step
    out = {}
    for x in PH:
        p, tt = d["p_" + x][m], t[m]
        reach = np.nonzero((p - p0) / (p1 - p0) >= 0.632)[0]
        tau = float(tt[reach[0]] - t_step) if len(reach) else math.inf
        frac = {}
        for n in (2, 3):
            k = np.searchsorted(tt, t_step + n * tau) if math.isfinite(tau) else len(tt)
            frac[n] = float((p[k] - p0) / (p1 - p0)) if k < len(tt) else math.nan
        out[x] = (tau, frac[2], frac[3])
    return out


# ---- formatting --------------------------------------------------------------------------------
def f1(v):
    return "%.1f" % v


def verdict(ok):
    return "**reproduces**" if ok else "**does not reproduce**"


def passfail(ok):
    return "pass" if ok else "FAIL"


def rec_str(v):
    return "not recovered" if v is None else "%.3f" % v


def metrics_table(ms):
    hdr = ("| controller | window | t (s) | P_a (W) | P_b (W) | P_c (W) | Q_a (var) | Q_b (var) | Q_c (var) "
           "| I_a max (A) | I_b max (A) | I_c max (A) | f range (Hz) |")
    lines = [hdr, "|" + "---|" * 13]
    for c in CONTROLLERS:
        m = ms.get(c)
        if not m:
            continue
        for w in m["windows"]:
            lines.append("| %s | %s | %.2f-%.2f | %s | %s | %.3f-%.3f |" % (
                c, w["name"], w["t0_s"], w["t1_s"],
                " | ".join(f1(w["p_mean_w"][x]) for x in PH) + " | " +
                " | ".join(f1(w["q_mean_var"][x]) for x in PH),
                " | ".join("%.2f" % w["i_rms_max_a"][x] for x in PH), w["f_min_hz"], w["f_max_hz"]))
    return lines


def events_table(ms):
    lines = ["| controller | event | t (s) | P* a/b/c (W) | recovery a (s) | recovery b (s) | recovery c (s) |",
             "|---|---|---|---|---|---|---|"]
    for c in CONTROLLERS:
        m = ms.get(c)
        if not m:
            continue
        for e in m["events"]:
            lines.append("| %s | %s: %s | %.2f | %s | %s |" % (
                c, e["kind"], e["label"], e["t_s"], "/".join("%.0f" % e["p_ref_w"][x] for x in PH),
                " | ".join(rec_str(e["recovery_s"][x]) for x in PH)))
    return lines


# ---- comparison figure -------------------------------------------------------------------------
def compare_figure(out_dir, sc, ms):
    fig, ax = plt.subplots(len(CONTROLLERS), 2, figsize=(13, 8.5), sharex=True, sharey="col")
    allp = []
    for r, c in enumerate(CONTROLLERS):
        csv = os.path.join(out_dir, c, sc["name"], "timeseries.csv")
        if not os.path.exists(csv):
            continue
        d = load_csv(csv, ["t_s", "p_a", "p_b", "p_c", "p_ref_a", "irms_a", "irms_b", "irms_c"])
        t = d["t_s"]
        for x in PH:
            tag = " (faulty)" if x in sc["affected"] else ""
            ax[r, 0].plot(t, d["p_" + x], color=COLORS[x], lw=1.0, label="P_%s%s" % (x, tag))
            ax[r, 1].plot(t, d["irms_" + x], color=COLORS[x], lw=1.0, label="I_%s%s" % (x, tag))
        ax[r, 0].plot(t, d["p_ref_a"], color="k", lw=0.8, ls=":", label="P* per phase")
        ax[r, 1].axhline(IMAX, color="k", lw=0.8, ls=":", label="Imax = %g A" % IMAX)
        ax[r, 0].set_ylabel("%s\nactive power (W)" % c)
        ax[r, 1].set_ylabel("one-cycle rms (A)")
        for k in range(2):
            for e in ms[c]["events"]:
                ax[r, k].axvline(e["t_s"], color="0.5", lw=0.8, ls="--")
            ax[r, k].grid(alpha=0.3)
            ax[r, k].legend(loc="upper right", fontsize=7, ncol=2)
        allp.append(np.concatenate([d["p_" + x][t > 0.3] for x in PH]))
        ax[r, 0].set_title("%s: per-phase P (one-cycle)" % c, fontsize=9)
        ax[r, 1].set_title("%s: per-phase current (one-cycle rms)" % c, fontsize=9)
    if allp:   # same P axis in every row (clip the sub-cycle spikes at the clearing)
        lo, hi = np.percentile(np.concatenate(allp), [0.2, 99.8])
        ax[0, 0].set_ylim(min(lo, -20) - 20, max(hi, 220) + 30)
    for k in range(2):
        ax[-1, k].set_xlabel("time (s)")
    evs = ", ".join("%.2f s %s" % (e["t_s"], e["label"]) for e in ms[CONTROLLERS[0]]["events"])
    fig.suptitle("%s: controllers compared (dashed: %s)" % (sc["name"], evs))
    fig.tight_layout()
    path = os.path.join(out_dir, "compare", sc["name"] + ".png")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return os.path.relpath(path, out_dir)


def sc_p0(sc):
    """The per-phase P* before the step (the scenario's [initial] total, split equally)."""
    with open(sc["file"], "rb") as f:
        t = tomllib.load(f)
    return t["initial"]["p_total_w"] / 3.0


# ---- verdicts (metrics.json "verdicts", computed by svoc-sim from the scenario's [acceptance]) ----
def cell(s):
    return str(s).replace("|", "\\|")


def num(v):
    if v is None:
        return "-"
    return "%.4g" % v


def verdict_result(v):
    if not v.get("judged", True):
        return "info (not judged)"
    return passfail(v["ok"])


def judged_ok(vs):
    return all(v["ok"] for v in vs if v.get("judged", True))


def failed_names(vs):
    seen = []
    for v in vs:
        if v.get("judged", True) and not v["ok"] and v["criterion"] not in seen:
            seen.append(v["criterion"])
    return seen


def verdict_rows(vs):
    """One table row per verdict: criterion, what, window, phase, measured, limit, result."""
    lines = ["| criterion | what | window | phase | measured | limit | result |", "|---|---|---|---|---|---|---|"]
    for v in vs:
        meas = num(v.get("value")) + (" " + v.get("unit", "") if v.get("value") is not None else "")
        if v["check"] == "trip":
            meas = v.get("detail", "")
        lim = "" if v.get("limit") is None else "%s %s %s" % (v.get("op", ""), num(v["limit"]), v.get("unit", ""))
        lines.append("| %s | %s | %s [%.3g, %.3g) s | %s | %s | %s | %s |" % (
            v["criterion"], cell(v.get("label", "")), v["window"], v["t0_s"], v["t1_s"], v.get("phase") or "-",
            cell(meas), cell(lim), verdict_result(v)))
    return lines


def claims_lines(scs, ms, out):
    """The "Paper claims vs measured" section: each figure's verdicts."""
    L = []
    # ---- claims: the verdicts of each figure's run -----------------------------------------------
    byname = {sc["name"]: sc for sc in scs}

    def fig_no(name):
        return name.split("_")[0].replace("fig", "Fig. ").replace("Fig. 0", "Fig. ")

    def verdicts(name, c):
        return ms.get(name, {}).get(c, {}).get("verdicts", [])

    texts = {"step": "power tracking (settling, overshoot, final value, frequency)",
             "sag": "reactive support at the sagged phase(s); healthy phases nearly unaffected",
             "fault": "faulty-phase current limited, reactive injection, healthy phases unaffected; "
                      "recovery after clearing (not shown in the paper; the acceptance requires it)"}
    rows = []  # (figure, claim, controller, scenario, [verdict])
    for sc in scs:
        n = sc["name"]
        if n.startswith("fig07"):
            vs = [v for v in verdicts(n, "baseline") if v["criterion"].startswith("claim_")]
            rows.append(("Fig. 7", "existing VOC (baseline), phase a at 0.1 pu: phase-a current limited under Imax, "
                         "reactive support; healthy phases stop feeding power", "baseline", n, vs))
        elif sc["kind"] in texts and verdicts(n, "svoc"):
            rows.append((fig_no(n), texts[sc["kind"]], "svoc", n, verdicts(n, "svoc")))
        # The estimator contrast: the criteria that judge the controllers without the estimator.
        for c in ["baseline", "svoc-noest"]:
            vs = [v for v in verdicts(n, c) if v["check"] in ("p_deviation", "p_loss")]
            if vs and not n.startswith("fig07"):
                held = [v for v in verdicts(n, "svoc") if v["criterion"] == "healthy_p_held"]
                rows.append((fig_no(n) + " vs Fig. 7", "estimator contrast: without the feedback estimator (%s) "
                             "the healthy phases deviate from / lose their power in the one-phase fault; with it "
                             "(svoc) they hold it" % c, "svoc vs " + c, n, held + vs))

    L += ["", "## Paper claims vs measured", "",
          "Each verdict is svoc-sim's (metrics.json `verdicts`): the criteria, their windows and limits are the "
          "scenario's `[acceptance]` table (scenarios/paper/*.toml, format in scenarios/README.md), evaluated at "
          "every one-cycle value of the window unless the criterion says `statistic = \"mean\"`. This report "
          "holds no threshold of its own. `info` rows are reported, not judged (`report_only`).", ""]
    L += ["| figure | claim | controller | scenario | verdict |", "|---|---|---|---|---|"]
    for fig, claim, c, n, vs in rows:
        ok = judged_ok(vs) and bool(vs)
        failed = failed_names(vs)
        info_nm = sorted({v["criterion"] for v in vs if not v.get("judged", True) and not v["ok"]})
        L.append("| %s | %s | %s | %s | %s%s%s |" % (fig, claim, c, n, verdict(ok),
                                                    "" if not failed else " (fails: " + "; ".join(failed) + ")",
                                                    "" if not info_nm else " (info, not met: " + "; ".join(info_nm) + ")"))
    L += ["", "### Details", ""]
    for fig, claim, c, n, vs in rows:
        L += ["#### %s (%s, %s): %s" % (fig, n, c, claim), ""] + verdict_rows(vs) + [""]
        if byname[n]["kind"] == "step" and c == "svoc":
            ev = [e for e in ms[n]["svoc"]["events"] if e["kind"] == "setpoint"][0]
            shape = step_shape(os.path.join(out, "svoc", n, "timeseries.csv"), ev["t_s"], sc_p0(byname[n]),
                               ev["p_ref_w"]["a"])
            L += ["First-order shape (measured, not judged: a first-order lag is at 86 %% at 2 tau and 95 %% at 3 tau): "
                  + ", ".join("%s tau = %.0f ms, %.0f %% / %.0f %%" % (x, 1000 * t, 100 * f2, 100 * f3)
                              for x, (t, f2, f3) in shape.items()), ""]

    L += ["### The same criteria on every controller (for comparison)", "",
          "The paper's claims are about the proposed controller (svoc); this table shows each scenario's verdicts "
          "for all three controllers (the criteria that apply to each: a criterion may name its controllers). "
          "Cells: criteria passed / judged, and the failed ones.", "",
          "| scenario | " + " | ".join(CONTROLLERS) + " |", "|---|" + "---|" * len(CONTROLLERS)]
    for sc in scs:
        cells = []
        for c in CONTROLLERS:
            vs = [v for v in verdicts(sc["name"], c) if v.get("judged", True)]
            if not vs:
                cells.append("-")
                continue
            names = sorted({v["criterion"] for v in vs})
            bad = failed_names(vs)
            cells.append("%d/%d%s" % (len(names) - len(bad), len(names), (" (" + "; ".join(bad) + ")") if bad else ""))
        L.append("| %s | %s |" % (sc["name"], " | ".join(cells)))
    return L


def scenario_lines(scs, ms, out):
    """The "Scenarios" section: metric tables, recovery times, figures."""
    L = []
    # ---- per scenario ---------------------------------------------------------------------------
    L += ["", "## Scenarios", ""]
    for sc in scs:
        n = sc["name"]
        L += ["### %s" % n, "", "%s (`%s`, %.1f s)." % (sc["description"], sc["file"], sc["duration_s"]), ""]
        if n not in ms:
            L += ["(no results)", ""]
            continue
        L += ["Per window, per phase: mean P, mean Q (one-cycle values), maximum one-cycle rms current; "
              "frequency range of the controller's oscillator.", ""]
        L += metrics_table(ms[n])
        L += ["", "Recovery time per event (P back within +-5 % of its setpoint and staying there until the "
              "next event or the end):", ""]
        L += events_table(ms[n])
        L.append("")
        if sc["kind"] == "fault" and len(ms[n]) == len(CONTROLLERS):
            rel = compare_figure(out, sc, ms[n])
            L += ["![%s: controllers compared](%s)" % (n, rel), ""]
        L.append("Figures: " + "; ".join(
            "%s: %s" % (c, ", ".join("[%s](%s/%s/%s.png)" % (k, c, n, k)
                                     for k in ("currents", "power", "voltages", "voltages_rms")))
            for c in CONTROLLERS if c in ms[n]))
        L += ["", "![%s svoc power](svoc/%s/power.png)" % (n, n), ""]
        if sc["kind"] != "step":
            L += ["![%s svoc currents](svoc/%s/currents.png)" % (n, n), ""]
        if n.startswith("fig07"):
            L += ["![%s baseline power](baseline/%s/power.png)" % (n, n), ""]
    return L


# ---- main --------------------------------------------------------------------------------------
def main(argv):
    global IMAX
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir", nargs="?", default=os.path.join(ROOT, "out", "report"))
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "rt_app", "app", "svoc-sim"))
    ap.add_argument("--scenarios", default=os.path.join(ROOT, "scenarios", "paper"))
    ap.add_argument("--solver", default="arkode", help="plant solver (one of svoc-sim --list-names)")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="runs in parallel (default 2)")
    ap.add_argument("--decimate", type=int, default=1, help="passed to svoc-sim (default 1: full rate)")
    ap.add_argument("--report-only", action="store_true", help="do not run, re-read OUT_DIR")
    ap.add_argument("--voltage-rms-figure", metavar="RUN_DIR", help=argparse.SUPPRESS)
    ap.add_argument("--title", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.voltage_rms_figure:
        voltage_rms_figure(a.voltage_rms_figure, a.title or os.path.basename(a.voltage_rms_figure))
        return 0
    if not os.access(a.sim, os.X_OK):
        sys.exit("report.py: %s is not an executable (build svoc-sim first)" % a.sim)
    names = list_names(a.sim)
    CONTROLLERS[:] = names["controllers"]
    if a.solver not in names["solvers"]:
        sys.exit("report.py: --solver %s: not one of %s" % (a.solver, ", ".join(names["solvers"])))
    IMAX = 10.0
    try:
        with open(os.path.join(ROOT, "config", "svoc.toml"), "rb") as f:
            IMAX = float(tomllib.load(f)["controller"]["loop"]["i_max_rms_a"])
    except (OSError, KeyError):
        pass
    out = os.path.abspath(a.out_dir)
    files = sorted(os.path.join(a.scenarios, f) for f in os.listdir(a.scenarios) if f.endswith(".toml"))
    scs = [scenario_info(os.path.relpath(f, ROOT) if f.startswith(ROOT) else f) for f in files]
    os.chdir(ROOT)
    t_start = time.monotonic()
    problems = []
    if not a.report_only:
        jobs = [(c, sc) for sc in scs for c in CONTROLLERS]
        with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            futs = [ex.submit(run_one, a.sim, a.solver, c, sc, out, a.decimate, []) for c, sc in jobs]
            for fu in cf.as_completed(futs):
                c, name, ok, msg = fu.result()
                print("%-24s %-10s %s %s" % (name, c, "ok " if ok else "ERR", msg), flush=True)
                if not ok:
                    problems.append("%s / %s: %s" % (name, c, msg))
    t_runs = time.monotonic() - t_start

    ms = {}
    for sc in scs:
        for c in CONTROLLERS:
            p = os.path.join(out, c, sc["name"], "metrics.json")
            if os.path.exists(p):
                ms.setdefault(sc["name"], {})[c] = load_json(p)

    L = ["# svoc-hil: paper scenarios, three controllers", ""]
    L.append("Generated by `scripts/report.sh` (%s) on the **%s** plant, %d runs in parallel. "
             "Metric definitions: README.md, \"Metrics (metrics.json)\"; format of this report: docs/REPORT_FORMAT.md." % (
                 time.strftime("%Y-%m-%d %H:%M"), a.solver, a.jobs))
    try:
        rev = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"], capture_output=True,
                             text=True).stdout.strip()
        if rev:
            L.append("Source revision: `%s`." % rev)
    except OSError:
        pass
    sim_s = sum(m["steps"] * 50e-6 for d in ms.values() for m in d.values())
    wall_s = sum(m["wall_s"] for d in ms.values() for m in d.values())
    n_runs = sum(len(d) for d in ms.values())
    L += ["", "## Speed", "",
          "Whole set (%d runs, %d scenarios x %d controllers): %.1f s simulated in %.2f s of summed loop wall time "
          "(metrics.json `wall_s`): **%.1fx real time** (%s plant, full-rate timeseries.csv written inside the "
          "loop, %d runs sharing 2 cores). The in-process benchmark without time series is scripts/sim_speed.sh." % (
              n_runs, len(scs), len(CONTROLLERS), sim_s, wall_s, sim_s / wall_s if wall_s else 0, a.solver, a.jobs)]
    if not a.report_only:
        L.append("Runs and plots took %.1f s of wall-clock time." % t_runs)
    if problems:
        L += ["", "**Problems:**", ""] + ["- " + p for p in problems]

    L += claims_lines(scs, ms, out)
    L += scenario_lines(scs, ms, out)

    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print("report: %s (%d runs, %.1f s)" % (os.path.join(out, "summary.md"), n_runs, time.monotonic() - t_start))
    return 1 if problems else 0


IMAX = 10.0

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
