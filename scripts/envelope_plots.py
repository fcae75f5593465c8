#!/usr/bin/python3
"""Heat maps and table figures of an svoc-envelope run (svoc-envelope calls it; format of the inputs:
scenarios/README.md, "svoc-envelope outputs").

    /usr/bin/python3 scripts/envelope_plots.py OUT_DIR

Reads OUT_DIR/results.json and writes OUT_DIR/plots/:
* <family>_<criterion>.png for every family with a residual x phase-jump grid (kind "fault"): one panel
  per phase set (columns) and fault duration (rows), x = residual (pu), y = phase jump (deg); a cell is
  green if every verdict of the criterion passed in that case, red if one failed, grey if the criterion
  does not apply there (e.g. healthy phases of a three-phase fault); the number is the worst value
  (unit in the title). <family>_all.png: the case's overall outcome.
* <family>_table.png for the other families: one row per case, one column per criterion, the worst
  value in each cell, coloured the same way.
Needs Debian's python3-matplotlib and numpy. Exit status 1 if results.json is unreadable.
"""
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
import numpy as np  # noqa: E402

GREEN, RED, GREY = "#4caf50", "#e53935", "#d9d9d9"
PHASE_ORDER = ["a", "b", "c", "ab", "bc", "ca", "abc"]


def worst(rows):
    """(ok, worst value, unit) of one case's judged rows of one criterion; None if there are none."""
    judged = [r for r in rows if r.get("judged", True)]
    if not judged:
        return None
    ok = all(r["ok"] for r in judged)
    vals = [r for r in judged if r.get("value") is not None]
    if not vals:
        return ok, None, judged[0].get("unit", "")

    def badness(r):  # how close to (or beyond) the limit: > 1 fails
        v, lim, op = r["value"], r.get("limit"), r.get("op", "<=")
        if lim is None or op == "":
            return 0.0
        if op == "<=":
            return v / lim if lim else (math.inf if v > 0 else 0.0)
        return lim / v if v else math.inf

    w = max(vals, key=badness)
    return ok, w["value"], w.get("unit", "")


def fmt(v):
    if v is None:
        return ""
    a = abs(v)
    if a >= 100:
        return "%.0f" % v
    if a >= 10:
        return "%.1f" % v
    return "%.2g" % v


def by_case(doc):
    rows = {}
    for r in doc["rows"]:
        rows.setdefault(r["case"], {}).setdefault(r["criterion"], []).append(r)
    return rows


def criteria_of(doc, family):
    seen = []
    for r in doc["rows"]:
        if r["family"] == family and r["criterion"] not in seen and r["criterion"] != "completed":
            seen.append(r["criterion"])
    return seen


def labels(doc):
    return {r["criterion"]: r.get("label") or r["criterion"] for r in doc["rows"]}


def grid_figure(doc, family, criterion, cases, rows, out):
    phases = [p for p in PHASE_ORDER if any(c["params"].get("phases") == p for c in cases)]
    res = sorted({float(c["params"]["residual_pu"]) for c in cases})
    jumps = sorted({float(c["params"].get("phase_jump_deg") or 0.0) for c in cases})
    durs = sorted({float(c["params"]["fault_s"]) for c in cases})
    fig, axes = plt.subplots(len(durs), len(phases), figsize=(2.6 * len(phases) + 1, 2.4 * len(durs) + 1.2),
                             squeeze=False, sharex=True, sharey=True)
    cmap = ListedColormap([GREY, GREEN, RED])
    unit = ""
    for i, d in enumerate(durs):
        for j, p in enumerate(phases):
            ax = axes[i][j]
            z = np.zeros((len(jumps), len(res)))
            txt = {}
            for c in cases:
                pr = c["params"]
                if pr.get("phases") != p or float(pr["fault_s"]) != d:
                    continue
                y, x = jumps.index(float(pr.get("phase_jump_deg") or 0.0)), res.index(float(pr["residual_pu"]))
                if criterion == "all":
                    z[y, x] = 1 if c["ok"] else 2
                    continue
                w = worst(rows.get(c["name"], {}).get(criterion, []))
                if w is None:
                    continue
                z[y, x] = 1 if w[0] else 2
                txt[(y, x)] = fmt(w[1])
                unit = w[2] or unit
            ax.imshow(z, cmap=cmap, vmin=0, vmax=2, origin="lower", aspect="auto")
            for (y, x), t in txt.items():
                ax.text(x, y, t, ha="center", va="center", fontsize=5.5)
            ax.set_xticks(range(len(res)))
            ax.set_xticklabels(["%g" % r for r in res], rotation=90, fontsize=6)
            ax.set_yticks(range(len(jumps)))
            ax.set_yticklabels(["%+g" % v for v in jumps], fontsize=6)
            if i == 0:
                ax.set_title("phases %s" % p, fontsize=9)
            if j == 0:
                ax.set_ylabel("%g s fault\nphase jump (deg)" % d, fontsize=8)
            if i == len(durs) - 1:
                ax.set_xlabel("residual (pu)", fontsize=8)
    what = "every criterion (case outcome)" if criterion == "all" else labels(doc).get(criterion, criterion)
    fig.suptitle("%s, %s (%s): %s\n%s%s" % (doc["matrix"], family, doc["controller"], criterion, what,
                                           " - worst value in %s; green pass, red FAIL, grey not applicable" % unit
                                           if unit else " - green pass, red FAIL, grey not applicable"), fontsize=9)
    # (tight_layout costs seconds per figure of 14 panels; a fixed layout does not)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.12 if len(durs) > 1 else 0.22, top=0.84 if len(durs) > 1 else 0.74,
                        wspace=0.08, hspace=0.12)
    fig.savefig(os.path.join(out, "%s_%s.png" % (family, criterion)), dpi=110)
    plt.close(fig)


def table_figure(doc, family, cases, rows, out):
    crits = criteria_of(doc, family)
    if not crits:
        return
    fig_h = 0.28 * len(cases) + 1.8
    fig, ax = plt.subplots(figsize=(1.05 * len(crits) + 4.5, fig_h))
    ax.axis("off")
    cell, colours = [], []
    for c in cases:
        line, col = [], []
        for k in crits:
            w = worst(rows.get(c["name"], {}).get(k, []))
            if w is None:
                line.append("")
                col.append(GREY)
            else:
                line.append(fmt(w[1]) + (" " + w[2] if w[1] is not None and w[2] else ""))
                col.append(GREEN if w[0] else RED)
        cell.append(line)
        colours.append(col)
    t = ax.table(cellText=cell, cellColours=colours, rowLabels=[c["name"] for c in cases],
                 colLabels=[k.replace("_", "\n") for k in crits], loc="center", cellLoc="center")
    t.auto_set_font_size(False)
    t.set_fontsize(6)
    for (r, _c), cl in t.get_celld().items():
        cl.set_height(1.0 / (len(cases) + 3) * (2.2 if r == 0 else 1.0))
    ax.set_title("%s, %s (%s): worst value per criterion; green pass, red FAIL, grey not applicable" % (
        doc["matrix"], family, doc["controller"]), fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "%s_table.png" % family), dpi=110)
    plt.close(fig)


def main(argv):
    if len(argv) != 1:
        sys.exit(__doc__)
    d = argv[0]
    try:
        with open(os.path.join(d, "results.json")) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        print("envelope_plots.py: %s" % e, file=sys.stderr)
        return 1
    out = os.path.join(d, "plots")
    os.makedirs(out, exist_ok=True)
    rows = by_case(doc)
    n = 0
    for fam in doc["families"]:
        cases = [c for c in doc["cases"] if c["family"] == fam]
        if not cases:
            continue
        if cases[0]["kind"] == "fault":
            for k in ["all"] + criteria_of(doc, fam):
                grid_figure(doc, fam, k, cases, rows, out)
                n += 1
        else:
            table_figure(doc, fam, cases, rows, out)
            n += 1
    print("envelope_plots.py: %d figures in %s" % (n, out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
