#!/usr/bin/python3
"""Grid-code report of an svoc-envelope run: the tested points on a code's voltage-time ride-through
curve, the reactive and negative-sequence current injected versus dip depth, and the frequency
ride-through table. Figures from the codes (config/gridcodes/*.toml) are drawn next to the measurements:
reported, never asserted.

    /usr/bin/python3 scripts/gridcode_report.py OUT_DIR [--code ieee2800|rfg|all] [--criteria a,b,...]

Reads OUT_DIR/results.json (svoc-envelope) and writes OUT_DIR/gridcode/: vrt_<code>.png,
sequence_currents.png, frequency.png and report.md. A tested point (phase set, residual, fault duration)
is green if every case at it (every phase jump) passed, red otherwise; --criteria limits "passed" to the
named criteria (e.g. no_trip,recovery,faulty_i_rms). Needs Debian's python3-matplotlib and numpy.
"""
import argparse
import json
import math
import os
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PHASE_ORDER = ["a", "b", "c", "ab", "bc", "ca", "abc"]
COLOURS = dict(zip(PHASE_ORDER, ["tab:red", "tab:orange", "tab:blue", "tab:purple", "tab:green", "tab:brown", "k"]))


# The keys a grid-code file may have, per table (as the C++ loaders do: an unknown table or key is refused,
# naming it and the allowed ones). A table's value is its keys; a list value names the keys of each element
# of an array of tables. The voltage ride-through is either IEEE 2800's bands or RfG's profile parameters,
# the frequency bands deviations from nominal (df_*) or absolute frequencies (f_*).
GRIDCODE_KEYS = {
    "name": None, "title": None,
    "voltage_ride_through": {
        "source": None, "bands": ["v_min_pu", "v_max_pu", "t_s", "region"],
        "u_ret_pu": None, "u_clear_pu": None, "u_rec1_pu": None, "u_rec2_pu": None,
        "t_clear_s": None, "t_rec1_s": None, "t_rec2_s": None, "t_rec3_s": None,
    },
    "current_injection": {"source": None, "i_neg_angle_deg": None, "step_response_cycles": None, "settling_cycles": None},
    "frequency_ride_through": {
        "source": None, "bands": ["df_min_hz", "df_max_hz", "f_min_hz", "f_max_hz", "t_s"],
        "rocof_hz_per_s": None, "rocof_source": None,
    },
}
GRIDCODE_REQUIRED = ("name", "title", "voltage_ride_through", "frequency_ride_through")


class GridCodeError(Exception):
    """A grid-code file the report refuses: the message names the file, the key and the allowed ones."""


def check_keys(path, table, allowed, prefix=""):
    """Refuses an unknown table or key of `table` (allowed: GRIDCODE_KEYS or one of its sub-tables)."""
    for k, v in table.items():
        key = prefix + k
        if k not in allowed:
            what = "table" if isinstance(v, dict) else "key"
            raise GridCodeError("%s: %s: unknown %s (allowed: %s)" % (path, key, what, ", ".join(sorted(allowed))))
        sub = allowed[k]
        if isinstance(sub, dict):
            if not isinstance(v, dict):
                raise GridCodeError("%s: %s: expected a table ([%s])" % (path, key, key))
            check_keys(path, v, sub, key + ".")
        elif isinstance(sub, list):
            if not isinstance(v, list) or not all(isinstance(e, dict) for e in v):
                raise GridCodeError("%s: %s: expected an array of tables" % (path, key))
            for i, e in enumerate(v):
                check_keys(path, e, dict.fromkeys(sub), "%s[%d]." % (key, i))
        elif isinstance(v, dict):
            raise GridCodeError("%s: %s: expected a value, not a table" % (path, key))


def load_code(path):
    """One grid-code file, its tables and keys checked (GridCodeError naming file and key)."""
    try:
        with open(path, "rb") as fh:
            c = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise GridCodeError("%s: %s" % (path, e)) from e
    check_keys(path, c, GRIDCODE_KEYS)
    for k in GRIDCODE_REQUIRED:
        if k not in c:
            raise GridCodeError("%s: %s: missing" % (path, k))
    return c


def load_codes(which):
    codes = {}
    d = os.path.join(ROOT, "config", "gridcodes")
    for f in sorted(os.listdir(d)):
        if f.endswith(".toml"):
            c = load_code(os.path.join(d, f))
            if which in ("all", c["name"]):
                codes[c["name"]] = c
    return codes


def rated_current():
    with open(os.path.join(ROOT, "config", "svoc.toml"), "rb") as f:
        c = tomllib.load(f)["controller"]
    return c["s_rated_va"] / 3.0 / c["v_n_rms"], c["f_n_hz"]


def case_passed(case, rows, criteria):
    if not criteria:
        return case["ok"]
    return case["completed"] and all(r["ok"] for r in rows if r["criterion"] in criteria and r.get("judged", True))


def vrt_boundary(code):
    """(t, v) polyline: the lowest voltage the code requires riding through, against the dip's duration."""
    v = code["voltage_ride_through"]
    if "bands" in v:
        t, u = [0.001], [0.0]
        for b in sorted(v["bands"], key=lambda b: b["v_min_pu"]):
            if math.isinf(b["t_s"]):
                t += [t[-1], 100.0]
                u += [b["v_min_pu"], b["v_min_pu"]]
                break
            t += [t[-1], b["t_s"]]
            u += [b["v_min_pu"], b["v_min_pu"]]
        return t[1:], u[1:]
    t = [0.001, v["t_clear_s"], v["t_clear_s"], v["t_rec2_s"], v["t_rec3_s"], 100.0]
    u = [v["u_ret_pu"], v["u_ret_pu"], v["u_clear_pu"], v["u_rec1_pu"], v["u_rec2_pu"], v["u_rec2_pu"]]
    return t, u


def required(code, t, v):
    """Must a dip to v lasting t be ridden through under the code?"""
    bt, bu = vrt_boundary(code)
    return v >= float(np.interp(t, bt, bu)) - 1e-9


def vrt_figure(doc, code, rows, criteria, out):
    pts = {}
    for c in doc["cases"]:
        p = c["params"]
        if c["kind"] != "fault" or "residual_pu" not in p:
            continue
        key = (p["phases"], float(p["fault_s"]), float(p["residual_pu"]))
        good = case_passed(c, rows.get(c["name"], []), criteria)
        n_ok, n = pts.get(key, (0, 0))
        pts[key] = (n_ok + (1 if good else 0), n + 1)
    phases = [p for p in PHASE_ORDER if any(k[0] == p for k in pts)]
    if not phases:
        return None
    fig, axes = plt.subplots(1, len(phases), figsize=(3.0 * len(phases), 3.8), sharey=True, squeeze=False)
    bt, bu = vrt_boundary(code)
    for ax, ph in zip(axes[0], phases):
        ax.step(bt, bu, where="post", color="k", lw=1.2, label="ride-through boundary")
        for (p, t, v), (n_ok, n) in pts.items():
            if p != ph:
                continue
            colour = "tab:green" if n_ok == n else "tab:red"
            ax.scatter([t], [v], s=28, marker="o", edgecolors=colour,
                       facecolors=colour if required(code, t, v) else "none", zorder=3)
            if n_ok != n:
                ax.annotate("%d/%d" % (n - n_ok, n), (t, v), fontsize=5, xytext=(3, 2), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_xlim(0.05, 20)
        ax.set_ylim(-0.03, 1.1)
        ax.set_title("phases %s" % ph, fontsize=9)
        ax.set_xlabel("dip duration (s)", fontsize=8)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("residual voltage (pu)", fontsize=8)
    what = "criteria " + ", ".join(criteria) if criteria else "every criterion of the matrix"
    fig.suptitle("%s (%s): tested dips on the %s voltage-time curve\ngreen: every case at the point passed (%s); red: "
                 "n/m cases failed; filled: the code requires riding it through, hollow: below the boundary (may trip)" % (
                     doc["matrix"], doc["controller"], code["title"], what), fontsize=8)
    fig.tight_layout()
    name = "vrt_%s.png" % code["name"]
    fig.savefig(os.path.join(out, name), dpi=110)
    plt.close(fig)
    return name


def sequence_points(doc):
    """Per phase set: (dip depth, dIq+ pu, |I-| pu, angle deg, t_iq s, t_ineg s) of the longest no-jump faults."""
    i_rated, _ = rated_current()
    longest = max((float(c["params"]["fault_s"]) for c in doc["cases"] if c["kind"] == "fault"), default=None)
    pts = {}
    for c in doc["cases"]:
        p = c["params"]
        if c["kind"] != "fault" or float(p.get("phase_jump_deg") or 0) != 0 or float(p["fault_s"]) != longest:
            continue
        if p.get("load") == "true" and any(q["kind"] == "fault" and q["params"].get("load") != "true" for q in doc["cases"]):
            continue  # the no-load family when both exist
        ev = next((e for e in c["events"] if e.get("sequence")), None)
        if not ev:
            continue
        s = ev["sequence"]
        pts.setdefault(p["phases"], []).append((
            1.0 - float(p["residual_pu"]), (s["iq_pos_a"] - s["iq_pos_pre_a"]) / i_rated, s["i_neg_a"] / i_rated,
            s["i_neg_angle_deg"], s["iq_response_s"], s["i_neg_response_s"]))
    return {k: sorted(v) for k, v in pts.items()}, longest


def sequence_figure(doc, codes, out):
    pts, dur = sequence_points(doc)
    if not pts:
        return None, pts
    _, f_n = rated_current()
    fig, ax = plt.subplots(1, 4, figsize=(17, 4.2))
    for ph in [p for p in PHASE_ORDER if p in pts]:
        d = np.array([[np.nan if x is None else x for x in row] for row in pts[ph]], dtype=float)
        kw = dict(color=COLOURS[ph], marker="o", ms=3, lw=1, label="phases " + ph)
        ax[0].plot(d[:, 0], d[:, 1], **kw)
        ax[1].plot(d[:, 0], d[:, 2], **kw)
        ax[2].plot(d[:, 0], d[:, 3], **kw)
        ax[3].plot(d[:, 0], 1000 * d[:, 4], **kw)
        ax[3].plot(d[:, 0], 1000 * d[:, 5], color=COLOURS[ph], marker="x", ms=3, lw=0.6, ls="--")
    ieee = codes.get("ieee2800", {}).get("current_injection")
    if ieee:
        lo, hi = ieee["i_neg_angle_deg"]
        ax[2].axhspan(lo, hi, color="tab:green", alpha=0.15, label="IEEE 2800-2022: %g-%g deg" % (lo, hi))
        ax[3].axhline(1000 * ieee["step_response_cycles"] / f_n, color="k", ls=":",
                      label="IEEE 2800-2022 step response %g cycles" % ieee["step_response_cycles"])
        ax[3].axhline(1000 * ieee["settling_cycles"] / f_n, color="0.5", ls=":",
                      label="settling %g cycles" % ieee["settling_cycles"])
    titles = ["reactive current injected, positive sequence\n(Iq+ during - before, pu of rated current)",
              "negative-sequence current |I-|\n(pu of rated current)", "angle of I- relative to V- (deg)\n(+90: I- leads V-)",
              "response time to 90 % (ms): Iq+ (o), I- (x, dashed)\nfrom the one-cycle DFT, window included"]
    for a, t in zip(ax, titles):
        a.set_title(t, fontsize=8)
        a.set_xlabel("dip depth 1 - residual (pu)", fontsize=8)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=6, ncol=2)
    ax[2].legend(fontsize=6)
    ax[3].legend(fontsize=6)
    fig.suptitle("%s (%s): sequence currents versus dip depth (faults of %g s, no phase jump); reported, not asserted" % (
        doc["matrix"], doc["controller"], dur), fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "sequence_currents.png"), dpi=110)
    plt.close(fig)
    return "sequence_currents.png", pts


def band_time(code, f, f_n):
    fr = code.get("frequency_ride_through", {})
    for b in fr.get("bands", []):
        lo = b.get("f_min_hz", f_n + b.get("df_min_hz", 0.0))
        hi = b.get("f_max_hz", f_n + b.get("df_max_hz", 0.0))
        if lo <= f < hi or (f == hi and hi == max(x.get("f_max_hz", f_n + x.get("df_max_hz", 0)) for x in fr["bands"])):
            return b["t_s"]
    return 0.0


def frequency_rows(doc, rows, codes):
    _, f_n = rated_current()
    out = []
    for c in doc["cases"]:
        if c["kind"] not in ("frequency_step", "frequency_ramp"):
            continue
        p = c["params"]
        f = float(p["frequency_hz"])
        rocof = p.get("rocof_hz_s")
        crit = {}
        for r in rows.get(c["name"], []):
            if r.get("judged", True):
                crit[r["criterion"]] = crit.get(r["criterion"], True) and r["ok"]
        req = {n: band_time(k, f, f_n) for n, k in codes.items()}
        roc = {n: k.get("frequency_ride_through", {}).get("rocof_hz_per_s") for n, k in codes.items()}
        out.append((c["name"], f, rocof, p.get("load"), req, roc, c["ok"], crit, c["trips"]))
    return out


def fmt_t(t):
    return "unlimited" if math.isinf(t) else ("%g s" % t if t < 120 else "%g min" % (t / 60))


def frequency_figure(doc, frows, codes, out):
    if not frows:
        return None
    cols = ["case", "f (Hz)", "RoCoF (Hz/s)", "load"] + ["%s: required" % codes[n]["name"] for n in codes] + [
        "no trip", "synchronised", "P steady", "rating", "all criteria"]
    cell, colours = [], []
    for name, f, rocof, load, req, roc, ok, crit, trips in frows:
        def mark(keys):
            vals = [crit[k] for k in keys if k in crit]
            return ("pass" if all(vals) else "FAIL") if vals else "-"
        line = [name, "%g" % f, rocof or "step", load] + [fmt_t(req[n]) for n in codes] + [
            "pass" if not trips else "TRIP", mark(["sync", "sync_back"]), mark(["p_steady"]),
            mark(["rating_frequency", "rating_back"]), "pass" if ok else "FAIL"]
        cell.append(line)
        colours.append(["white"] * (4 + len(codes)) + [
            {"pass": "#a5d6a7", "FAIL": "#ef9a9a", "TRIP": "#ef9a9a"}.get(x, "#eeeeee") for x in line[4 + len(codes):]])
    fig, ax = plt.subplots(figsize=(2.0 + 1.25 * len(cols), 0.3 * len(cell) + 1.5))
    ax.axis("off")
    t = ax.table(cellText=cell, cellColours=colours, colLabels=cols, loc="center", cellLoc="center")
    t.auto_set_font_size(False)
    t.set_fontsize(6)
    ax.set_title("%s (%s): frequency ride-through; 'required' = the code's minimum time in the band (the bench holds "
                 "each excursion 1.5 s)" % (doc["matrix"], doc["controller"]), fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "frequency.png"), dpi=110)
    plt.close(fig)
    return "frequency.png"


def report_md(doc, codes, vrt, seq, seq_pts, freq, frows, criteria):
    L = ["# Grid-code report: %s, %s (%s plant)" % (doc["matrix"], doc["controller"], doc["solver"]), "",
         "From the svoc-envelope run in this folder (`results.json`; %d cases). The codes' figures are drawn next to "
         "the measurements and **reported, not asserted**: the run's acceptance is its matrix's `[acceptance]` table "
         "(summary.md). Sources (config/gridcodes/):" % doc["counts"]["cases"], ""]
    for c in codes.values():
        L.append("- **%s**: %s" % (c["title"], "; ".join(
            c[k]["source"] for k in ("voltage_ride_through", "current_injection", "frequency_ride_through") if k in c)))
    L += ["", "## Voltage-time ride-through", "",
          "Every tested dip (phase set, residual, duration) on the curve; green: every case at the point passed (%s), "
          "red: n/m failed." % ("criteria " + ", ".join(criteria) if criteria else "every criterion"), ""]
    L += ["![%s](%s)" % (v, v) for v in vrt if v]
    if seq:
        L += ["", "## Sequence currents versus dip depth", "",
              "Per fault event, the symmetrical components of the PCC voltage and the inverter current from one-cycle "
              "DFTs (metrics.json `events[].sequence`), averaged from 3 cycles after the onset to the clearing.", "",
              "![sequence currents](%s)" % seq, "",
              "| phases | dip depth (pu) | dIq+ (pu) | I- (pu) | angle I- to V- (deg) | Iq+ response (ms) | I- response (ms) |",
              "|---|---|---|---|---|---|---|"]
        for ph in [p for p in PHASE_ORDER if p in seq_pts]:
            for d, dq, ineg, ang, tq, tn in seq_pts[ph]:
                L.append("| %s | %.2f | %+.2f | %.2f | %s | %s | %s |" % (
                    ph, d, dq, ineg, "-" if ang is None else "%+.0f" % ang, "-" if tq is None else "%.1f" % (1000 * tq),
                    "-" if tn is None else "%.1f" % (1000 * tn)))
    if freq:
        L += ["", "## Frequency ride-through", "", "![frequency](%s)" % freq, "",
              "| case | f (Hz) | RoCoF (Hz/s) | load | " + " | ".join("%s required" % n for n in codes) +
              " | trips | verdict |", "|---|---|---|---|" + "---|" * len(codes) + "---|---|"]
        for name, f, rocof, load, req, roc, ok, crit, trips in frows:
            L.append("| %s | %g | %s | %s | %s | %s | %s |" % (
                name, f, rocof or "step", load, " | ".join(fmt_t(req[n]) for n in codes),
                "; ".join(t["cause"] for t in trips) or "none", "pass" if ok else "FAIL"))
        L += ["", "Required RoCoF withstand: " + "; ".join(
            "%s %s Hz/s" % (c["title"], c.get("frequency_ride_through", {}).get("rocof_hz_per_s")) for c in codes.values())]
    return "\n".join(L) + "\n"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--code", default="all", choices=["all", "ieee2800", "rfg"])
    ap.add_argument("--criteria", default="", help="comma-separated criteria that decide green/red (default: all)")
    a = ap.parse_args(argv)
    try:
        with open(os.path.join(a.out_dir, "results.json")) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        print("gridcode_report.py: %s" % e, file=sys.stderr)
        return 1
    try:
        codes = load_codes(a.code)
    except GridCodeError as e:
        print("gridcode_report.py: %s" % e, file=sys.stderr)
        return 2
    criteria = [c for c in a.criteria.split(",") if c]
    rows = {}
    for r in doc["rows"]:
        rows.setdefault(r["case"], []).append(r)
    out = os.path.join(a.out_dir, "gridcode")
    os.makedirs(out, exist_ok=True)
    vrt = [vrt_figure(doc, c, rows, criteria, out) for c in codes.values()]
    seq, seq_pts = sequence_figure(doc, codes, out)
    frows = frequency_rows(doc, rows, codes)
    freq = frequency_figure(doc, frows, codes, out)
    tmp = os.path.join(out, "report.md.tmp")
    with open(tmp, "w") as f:
        f.write(report_md(doc, codes, vrt, seq, seq_pts, freq, frows, criteria))
    os.replace(tmp, os.path.join(out, "report.md"))
    print("gridcode_report.py: %s" % os.path.join(out, "report.md"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
