#!/usr/bin/python3
"""Runs the paper's scenario set with the three controllers and writes a Markdown report.

    /usr/bin/python3 scripts/report.py --sim build/rt_app/app/svoc-sim [OUT_DIR]

For every scenario in scenarios/paper/ and every controller (svoc, svoc-noest, baseline) it runs
svoc-sim on the ARKODE plant (--solver arkode), 2 runs in parallel, into
OUT_DIR/<controller>/<scenario>/ (timeseries.csv, metrics.json), draws the run's figures with
scripts/plot_run.py, draws one comparison figure per fault scenario (the three controllers' per-phase
P and one-cycle rms current, OUT_DIR/compare/<scenario>.png), and writes OUT_DIR/summary.md:
metric tables, recovery times, the figures, and "Paper claims vs measured" with verdicts computed
against the issue's acceptance thresholds (listed in the report; never adjusted to fit).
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
CONTROLLERS = ["svoc", "svoc-noest", "baseline"]
PH = "abc"
COLORS = {"a": "tab:red", "b": "tab:orange", "c": "tab:blue"}

# ---- acceptance thresholds (issue 3); the report prints them next to every verdict -------------
TH = {
    "step_band": 0.02,        # power step: every phase within +-2 % of the new per-phase setpoint ...
    "step_settle_s": 0.300,   # ... from at most 300 ms after the step on
    "step_overshoot": 0.25,   # overshoot <= 25 % of the step
    "sag_dq_min": 100.0,      # 10 % sag: sagged phase(s) Q >= +100 var over the pre-fault window
    "sag_healthy_dq": 20.0,   # healthy phases |dQ| <= 20 var
    "sag_healthy_dp": 0.10,   # healthy phases |dP| <= 10 % of their pre-fault P
    "fault_irms": 10.5,       # fault: faulty-phase max one-cycle rms <= 10.5 A in window fault_3cyc
    "fault_irms_abs": 1.3,    # ... and never above 1.3 x Imax (whole run after start-up)
    "fault_healthy_p": 0.05,  # healthy phases P within +-5 % of 200 W in window fault (mean and every cycle)
    "contrast_loss": 0.25,    # without the estimator: healthy phases off by > 25 %
    "recovery_s": 1.0,        # after the clearing every phase within +-5 % of P* within 1 s
    "f_band": 0.5,            # frequency 50 +- 0.5 Hz
    "stop_feeding": 0.10,     # Fig. 7 strict reading: "stop feeding power" = mean P < 10 % of P*
}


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
    if r.returncode not in (0, 1) or not os.path.exists(os.path.join(d, "metrics.json")):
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
    return controller, sc["name"], r.returncode == 0, msg + ("" if r.returncode == 0 else "; " + log.strip())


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


# ---- measurements from the time series ---------------------------------------------------------
def step_response(csv, t_step, p0, p1):
    d = load_csv(csv, ["t_s", "p_a", "p_b", "p_c"])
    t = d["t_s"]
    m = t >= t_step
    out = {}
    for x in PH:
        p = d["p_" + x][m]
        tt = t[m]
        outside = np.abs(p - p1) > TH["step_band"] * p1
        settle = (tt[outside][-1] - t_step) if outside.any() else 0.0
        if outside.any() and tt[outside][-1] >= t[-1] - 1e-9:
            settle = math.inf
        peak = float(p.max())
        reach = np.nonzero(p >= p0 + 0.632 * (p1 - p0))[0]
        tau = float(tt[reach[0]] - t_step) if len(reach) else math.inf
        frac = {}
        for n in (2, 3):
            k = np.searchsorted(tt, t_step + n * tau) if math.isfinite(tau) else len(tt)
            frac[n] = float((p[k] - p0) / (p1 - p0)) if k < len(tt) else math.nan
        out[x] = {"settle_s": float(settle), "overshoot": (peak - p1) / (p1 - p0), "tau_s": tau,
                  "frac2": frac[2], "frac3": frac[3]}
    return out


def p_range(csv, t0, t1):
    d = load_csv(csv, ["t_s", "p_a", "p_b", "p_c"])
    m = (d["t_s"] >= t0) & (d["t_s"] < t1)
    return {x: (float(d["p_" + x][m].min()), float(d["p_" + x][m].max())) for x in PH}


# ---- formatting --------------------------------------------------------------------------------
def f1(v):
    return "%.1f" % v


def win(m, name):
    for w in m["windows"]:
        if w["name"] == name:
            return w
    raise KeyError(name)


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


# ---- checks ------------------------------------------------------------------------------------
class Check:
    """One judged check (ok True/False), or an informative one (ok None; met: True/False/None)."""

    def __init__(self, what, threshold, measured, ok, met=None):
        self.what, self.threshold, self.measured, self.ok, self.met = what, threshold, measured, ok, met

    def result(self):
        if self.ok is not None:
            return passfail(self.ok)
        return "info" if self.met is None else ("info: met" if self.met else "info: not met")


def cell(s):
    return str(s).replace("|", "\\|")


def loss_check(what, fw, healthy):
    """The healthy phases together deliver less than (1 - 25 %) of their setpoint (the issue's "lose more
    than 25 % of the healthy phases' power")."""
    tot = sum(fw["p_mean_w"][x] for x in healthy)
    ref = 200.0 * len(healthy)
    return Check(what, "sum of healthy-phase mean P in window fault < %.0f %% of %.0f W (loss > %.0f %%)" % (
        100 * (1 - TH["contrast_loss"]), ref, 100 * TH["contrast_loss"]),
                 "%s; sum %.1f W (loss %.0f %%)" % (", ".join("%s %.1f W" % (x, fw["p_mean_w"][x]) for x in healthy),
                                                    tot, 100 * (ref - tot) / ref),
                 (ref - tot) / ref > TH["contrast_loss"])


def info(ch, what):
    return Check(what, ch.threshold, ch.measured, None, ch.ok)


def freq_check(m):
    o = m["overall"]
    ok = abs(o["f_min_hz"] - 50) <= TH["f_band"] and abs(o["f_max_hz"] - 50) <= TH["f_band"]
    return Check("frequency", "50 +- %.1f Hz (whole run after start-up)" % TH["f_band"],
                 "%.3f-%.3f Hz" % (o["f_min_hz"], o["f_max_hz"]), ok)


def step_checks(sc, m, csv):
    ev = [e for e in m["events"] if e["kind"] == "setpoint"][0]
    p1 = ev["p_ref_w"]["a"]
    p0 = sc_p0(sc)
    sr = step_response(csv, ev["t_s"], p0, p1)
    after = win(m, "after")
    res = [
        Check("settling", "every phase within +-%.0f %% of %.0f W from <= %.0f ms after the step" % (
            100 * TH["step_band"], p1, 1000 * TH["step_settle_s"]),
              ", ".join("%s %s" % (x, "never" if not math.isfinite(sr[x]["settle_s"]) else
                                   "%.0f ms" % (1000 * sr[x]["settle_s"])) for x in PH),
              all(sr[x]["settle_s"] <= TH["step_settle_s"] for x in PH)),
        Check("overshoot", "<= %.0f %% of the step" % (100 * TH["step_overshoot"]),
              ", ".join("%s %.1f %%" % (x, 100 * sr[x]["overshoot"]) for x in PH),
              all(sr[x]["overshoot"] <= TH["step_overshoot"] for x in PH)),
        Check("final value", "window 'after' mean within +-%.0f %% of %.0f W" % (100 * TH["step_band"], p1),
              "/".join(f1(after["p_mean_w"][x]) for x in PH) + " W",
              all(abs(after["p_mean_w"][x] - p1) <= TH["step_band"] * p1 for x in PH)),
        Check("first-order shape (not judged: no threshold in the issue)",
              "tau = time to 63 %; a first-order lag is at 86 % at 2 tau and 95 % at 3 tau "
              "('met' here: within +-10 points at 2 tau)",
              ", ".join("%s tau=%.0f ms, %.0f %% / %.0f %%" % (x, 1000 * sr[x]["tau_s"], 100 * sr[x]["frac2"],
                                                             100 * sr[x]["frac3"]) for x in PH), None,
              all(abs(sr[x]["frac2"] - 0.865) <= 0.10 for x in PH)),
        freq_check(m),
    ]
    return res


def sc_p0(sc):
    with open(sc["file"], "rb") as f:
        t = tomllib.load(f)
    return t["initial"]["p_total_w"] / 3.0


def sag_checks(sc, m):
    pre, sag = win(m, "pre"), win(m, "sag")
    res = []
    for x in PH:
        dq = sag["q_mean_var"][x] - pre["q_mean_var"][x]
        dp = sag["p_mean_w"][x] - pre["p_mean_w"][x]
        if x in sc["affected"]:
            res.append(Check("Q support, sagged %s" % x, "dQ >= +%.0f var (sag vs pre)" % TH["sag_dq_min"],
                             "dQ = %+.1f var (%.1f -> %.1f)" % (dq, pre["q_mean_var"][x], sag["q_mean_var"][x]),
                             dq >= TH["sag_dq_min"]))
        else:
            res.append(Check("healthy %s unaffected" % x, "|dQ| <= %.0f var and |dP| <= %.0f %%" % (
                TH["sag_healthy_dq"], 100 * TH["sag_healthy_dp"]),
                             "dQ = %+.1f var, dP = %+.1f W (%+.1f %%)" % (dq, dp, 100 * dp / pre["p_mean_w"][x]),
                             abs(dq) <= TH["sag_healthy_dq"] and abs(dp) <= TH["sag_healthy_dp"] * abs(pre["p_mean_w"][x])))
    res.append(freq_check(m))
    return res


def fault_checks(sc, m, csv):
    f3, fw = win(m, "fault_3cyc"), win(m, "fault")
    res = []
    faulty = [x for x in PH if x in sc["affected"]]
    healthy = [x for x in PH if x not in sc["affected"]]
    res.append(Check("faulty-phase current limit", "max one-cycle rms in fault_3cyc <= %.1f A" % TH["fault_irms"],
                     ", ".join("%s %.2f A" % (x, f3["i_rms_max_a"][x]) for x in faulty),
                     all(f3["i_rms_max_a"][x] <= TH["fault_irms"] for x in faulty)))
    o = m["overall"]["i_rms_max_a"]
    res.append(Check("never above 1.3 Imax", "max one-cycle rms (whole run) <= %.1f A" % (TH["fault_irms_abs"] * IMAX),
                     ", ".join("%s %.2f A" % (x, o[x]) for x in PH),
                     all(o[x] <= TH["fault_irms_abs"] * IMAX for x in PH)))
    res.append(Check("reactive injection, faulty", "mean Q in window fault > 0",
                     ", ".join("%s %+.1f var" % (x, fw["q_mean_var"][x]) for x in faulty),
                     all(fw["q_mean_var"][x] > 0 for x in faulty)))
    band = TH["fault_healthy_p"] * 200.0
    rng = p_range(csv, fw["t0_s"], fw["t1_s"])
    res.append(Check("healthy phases hold P", "200 W +- %.0f W: window-fault mean and every one-cycle value" % band,
                     ", ".join("%s mean %.1f W, range %.1f..%.1f W" % (x, fw["p_mean_w"][x], *rng[x]) for x in healthy),
                     all(abs(fw["p_mean_w"][x] - 200) <= band and rng[x][0] >= 200 - band and rng[x][1] <= 200 + band
                         for x in healthy)))
    clear = [e for e in m["events"] if e["kind"] == "grid" and e["label"].startswith("clear")]
    if clear:
        rc = clear[-1]["recovery_s"]
        a1, ac = win(m, "after_clear_1cyc"), win(m, "after_clear")
        res.append(Check("recovery after clearing", "every phase within +-5 %% of P* within %.0f s; one-cycle rms "
                         "<= Imax from 1 cycle after, |i| <= sqrt2 Imax" % TH["recovery_s"],
                         ", ".join("%s %s s" % (x, rec_str(rc[x])) for x in PH) + "; I max " +
                         "/".join("%.2f" % a1["i_rms_max_a"][x] for x in PH) + " A rms, |i| max " +
                         "/".join("%.1f" % ac["i_peak_max_a"][x] for x in PH) + " A",
                         all(rc[x] is not None and rc[x] <= TH["recovery_s"] for x in PH) and
                         all(a1["i_rms_max_a"][x] <= IMAX + 1e-9 for x in PH) and
                         all(ac["i_peak_max_a"][x] <= math.sqrt(2) * IMAX + 1e-9 for x in PH)))
    res.append(freq_check(m))
    return res


def checks_for(sc, m, csv):
    if sc["kind"] == "step":
        return step_checks(sc, m, csv)
    if sc["kind"] == "sag":
        return sag_checks(sc, m)
    if sc["kind"] == "fault":
        return fault_checks(sc, m, csv)
    return [freq_check(m)]


# ---- main --------------------------------------------------------------------------------------
def main(argv):
    global IMAX
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir", nargs="?", default=os.path.join(ROOT, "out", "report"))
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "rt_app", "app", "svoc-sim"))
    ap.add_argument("--scenarios", default=os.path.join(ROOT, "scenarios", "paper"))
    ap.add_argument("--solver", default="arkode", choices=["arkode", "exact"])
    ap.add_argument("-j", "--jobs", type=int, default=2, help="runs in parallel (default 2)")
    ap.add_argument("--decimate", type=int, default=1, help="passed to svoc-sim (default 1: full rate)")
    ap.add_argument("--report-only", action="store_true", help="do not run, re-read OUT_DIR")
    ap.add_argument("--voltage-rms-figure", metavar="RUN_DIR", help=argparse.SUPPRESS)
    ap.add_argument("--title", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.voltage_rms_figure:
        voltage_rms_figure(a.voltage_rms_figure, a.title or os.path.basename(a.voltage_rms_figure))
        return 0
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
        if not os.access(a.sim, os.X_OK):
            sys.exit("report.py: %s is not an executable (build svoc-sim first)" % a.sim)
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

    # ---- claims ---------------------------------------------------------------------------------
    claims = []   # (figure, claim, controller, scenario, [Check])
    allchecks = {}  # (scenario, controller) -> [Check]
    for sc in scs:
        for c in CONTROLLERS:
            m = ms.get(sc["name"], {}).get(c)
            if m:
                allchecks[(sc["name"], c)] = checks_for(sc, m, os.path.join(out, c, sc["name"], "timeseries.csv"))
    byname = {sc["name"]: sc for sc in scs}

    def fig_no(name):
        return name.split("_")[0].replace("fig", "Fig. ").replace("Fig. 0", "Fig. ")

    rows = []
    # Fig. 7: the existing VOC (baseline) in the one-phase fault.
    f7 = [n for n in byname if n.startswith("fig07")]
    for n in f7:
        m = ms[n].get("baseline")
        if not m:
            continue
        f3, fw = win(m, "fault_3cyc"), win(m, "fault")
        healthy = [x for x in PH if x not in byname[n]["affected"]]
        ch = [Check("phase-a current limited", "max one-cycle rms in fault_3cyc <= %.1f A" % TH["fault_irms"],
                    "%.2f A" % f3["i_rms_max_a"]["a"], f3["i_rms_max_a"]["a"] <= TH["fault_irms"]),
              Check("phase-a reactive support", "mean Q_a in window fault > 0", "%+.1f var" % fw["q_mean_var"]["a"],
                    fw["q_mean_var"]["a"] > 0),
              loss_check("healthy phases lose power", fw, healthy),
              Check("healthy phases *stop* feeding power (strict reading, not judged)",
                    "each healthy phase's mean P in window fault < %.0f W" % (TH["stop_feeding"] * 200),
                    ", ".join("%s %.1f W" % (x, fw["p_mean_w"][x]) for x in healthy), None,
                    all(fw["p_mean_w"][x] < TH["stop_feeding"] * 200 for x in healthy)),
              info(freq_check(m), "frequency (not claimed for the existing VOC, not judged)")]
        rows.append(("Fig. 7", "existing VOC (baseline), phase a at 0.1 pu: phase-a current limited under Imax, "
                     "reactive support; healthy phases stop feeding power", "baseline", n, ch))
    texts = {"step": "power tracking, transient close to first order",
             "sag": "reactive support at the sagged phase(s); healthy phases nearly unaffected",
             "fault": "faulty-phase current limited, reactive injection, healthy phases unaffected; "
                      "recovery after clearing (not shown in the paper; issue requirement)"}
    for sc in scs:
        if sc["name"].startswith("fig07") or sc["kind"] not in texts:
            continue
        if (sc["name"], "svoc") in allchecks:
            rows.append((fig_no(sc["name"]), texts[sc["kind"]], "svoc", sc["name"], allchecks[(sc["name"], "svoc")]))
    # The estimator contrast (one-phase faults): one row per controller without the estimator.
    for n in [n for n in byname if byname[n]["kind"] == "fault" and byname[n]["affected"] == {"a"}
              and not n.startswith("fig07")]:
        ref = ms[n].get("svoc")
        if not ref:
            continue
        fr = win(ref, "fault")

        def dev_meas(fw):
            return ", ".join("%s %.1f W (%+.0f %%)" % (x, fw["p_mean_w"][x], 100 * (fw["p_mean_w"][x] - 200) / 200)
                             for x in "bc")
        svoc_ok = max(abs(fr["p_mean_w"][x] - 200) for x in "bc") <= TH["fault_healthy_p"] * 200
        for c in ["baseline", "svoc-noest"]:
            m = ms[n].get(c)
            if not m:
                continue
            fw = win(m, "fault")
            worst = max(abs(fw["p_mean_w"][x] - 200) / 200 for x in "bc")
            ch = [Check("svoc (with estimator) holds healthy P", "|dP| <= %.0f %% of 200 W (window fault mean)" % (
                      100 * TH["fault_healthy_p"]), dev_meas(fr), svoc_ok),
                  Check("%s: healthy phases deviate by > %.0f %%" % (c, 100 * TH["contrast_loss"]),
                        "max |dP| > %.0f %% of 200 W (what the integration test asserts)" % (
                            100 * TH["contrast_loss"]), dev_meas(fw), worst > TH["contrast_loss"]),
                  loss_check("%s: healthy phases *lose* power" % c, fw, "bc")]
            rows.append((fig_no(n) + " vs Fig. 7", "estimator contrast: without the feedback estimator (%s) the "
                         "healthy phases lose > 25 %% of their power in the one-phase fault; with it (svoc) they "
                         "hold 200 W" % c, "svoc vs " + c, n, ch))

    L += ["", "## Paper claims vs measured", "",
          "Verdicts are computed from metrics.json (and, for the power step and the every-cycle healthy-phase "
          "check, from timeseries.csv `p_a..p_c`, the one-cycle P) against the issue's acceptance thresholds:", ""]
    L += ["- power step: every phase within +-%.0f %% of the new setpoint from %.0f ms after the step on; "
          "overshoot <= %.0f %%; \"first order\" is reported (63 %% time tau, value at 2 tau and 3 tau) but not "
          "judged (no threshold in the issue)" % (100 * TH["step_band"], 1000 * TH["step_settle_s"],
                                                  100 * TH["step_overshoot"]),
          "- 10 %% sag: sagged phase mean Q (window sag) >= +%.0f var over window pre; healthy phases "
          "|dQ| <= %.0f var, |dP| <= %.0f %%" % (TH["sag_dq_min"], TH["sag_healthy_dq"], 100 * TH["sag_healthy_dp"]),
          "- fault: faulty-phase max one-cycle rms <= %.1f A in window fault_3cyc (3 cycles after onset) and "
          "<= %.1f x Imax = %.0f A over the whole run; faulty-phase mean Q > 0 in window fault; healthy phases "
          "200 W +- %.0f %% in window fault (mean and every one-cycle value)" % (
              TH["fault_irms"], TH["fault_irms_abs"], TH["fault_irms_abs"] * IMAX, 100 * TH["fault_healthy_p"]),
          "- recovery: after the clearing every phase's P within +-5 %% of P* within %.0f s (metrics.json "
          "recovery_s), one-cycle rms <= Imax = %.0f A from one cycle after the clearing, instantaneous "
          "|i| <= sqrt2 Imax" % (TH["recovery_s"], IMAX),
          "- contrast: baseline and svoc-noest healthy phases off by more than %.0f %% in window fault; "
          "the paper's word \"lose\" is checked separately" % (100 * TH["contrast_loss"]),
          "- frequency: 50 +- %.1f Hz over the whole run after start-up (t >= 0.3 s)" % TH["f_band"], ""]
    L += ["| figure | claim | controller | scenario | verdict |", "|---|---|---|---|---|"]
    for fig, claim, c, n, ch in rows:
        judged = [k for k in ch if k.ok is not None]
        ok = all(k.ok for k in judged)
        failed = [k.what for k in judged if not k.ok]
        notmet = [k.what for k in ch if k.ok is None and k.met is False]
        L.append("| %s | %s | %s | %s | %s%s%s |" % (fig, claim, c, n, verdict(ok),
                                                    "" if ok else " (fails: " + "; ".join(failed) + ")",
                                                    "" if not notmet else " (info, not met: " + "; ".join(notmet) + ")"))
    L += ["", "### Details", ""]
    for fig, claim, c, n, ch in rows:
        L += ["#### %s (%s, %s): %s" % (fig, n, c, claim), "",
              "| check | threshold | measured | result |", "|---|---|---|---|"]
        for k in ch:
            L.append("| %s | %s | %s | %s |" % (cell(k.what), cell(k.threshold), cell(k.measured), k.result()))
        L.append("")

    L += ["### The same checks on every controller (for comparison)", "",
          "The paper's claims are about the proposed controller (svoc); this table applies each scenario's "
          "checks to all three controllers. Cells: checks passed / checks judged, and the failed ones.", "",
          "| scenario | " + " | ".join(CONTROLLERS) + " |", "|---|" + "---|" * len(CONTROLLERS)]
    for sc in scs:
        cells = []
        for c in CONTROLLERS:
            ch = [k for k in allchecks.get((sc["name"], c), []) if k.ok is not None]
            if not ch:
                cells.append("-")
                continue
            bad = [k.what for k in ch if not k.ok]
            cells.append("%d/%d%s" % (len(ch) - len(bad), len(ch), (" (" + "; ".join(bad) + ")") if bad else ""))
        L.append("| %s | %s |" % (sc["name"], " | ".join(cells)))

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

    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print("report: %s (%d runs, %.1f s)" % (os.path.join(out, "summary.md"), n_runs, time.monotonic() - t_start))
    return 1 if problems else 0


IMAX = 10.0

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
