#!/usr/bin/env python3
"""Plots one run of svoc-sim (or of the HIL) like the paper's figures.

    scripts/plot_run.py OUT_DIR [--title TITLE]

Reads OUT_DIR/timeseries.csv (and metrics.json for event markers) and writes
OUT_DIR/currents.png, OUT_DIR/power.png (P and Q per phase, one-cycle values) and
OUT_DIR/voltages.png (PCC and grid-emulator voltages). Uses Debian's python3-matplotlib.
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = {"a": "tab:red", "b": "tab:orange", "c": "tab:blue"}


def load(out_dir):
    path = os.path.join(out_dir, "timeseries.csv")
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


def events(out_dir):
    try:
        with open(os.path.join(out_dir, "metrics.json")) as f:
            return json.load(f).get("events", [])
    except OSError:
        return []


def mark(ax, evs):
    for e in evs:
        ax.axvline(e["t_s"], color="0.6", lw=0.8, ls="--")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--title", default=None)
    a = ap.parse_args(argv)
    d = load(a.out_dir)
    evs = events(a.out_dir)
    t = d["t_s"]
    title = a.title or os.path.basename(os.path.normpath(a.out_dir))

    def figure(name, heading, rows, hlines=()):
        """One PNG with two stacked panels; rows = [(ylabel, [(column, label, style), ...]), ...]."""
        fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
        for x, (ylabel, curves) in zip(ax, rows):
            for col, label, p, style in curves:
                x.plot(t, d[col], color=COLORS[p], label=label, **style)
            x.set_ylabel(ylabel)
            mark(x, evs)
            x.grid(alpha=0.3)
        for row, y, label in hlines:
            ax[row].axhline(y, color="k", lw=0.8, ls=":", label=label)
        for x in ax:
            x.legend(loc="upper right", fontsize=8, ncol=4)
        ax[1].set_xlabel("time (s)")
        fig.suptitle(title + ": " + heading)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out_dir, name), dpi=110)
        plt.close(fig)

    thin, mid = {"lw": 0.6}, {"lw": 1.0}
    figure("currents.png", "individual phase currents",
           [("inverter current (A)", [("i_inv_" + p, "i_inv," + p, p, thin) for p in "abc"]),
            ("one-cycle rms (A)", [("irms_" + p, "phase " + p, p, mid) for p in "abc"])],
           hlines=[(1, 10.0, "Imax = 10 A rms")])
    figure("power.png", "per-phase power (one-cycle values; dotted: P*)",
           [("active power (W)", [("p_" + p, "P_" + p, p, mid) for p in "abc"]
             + [("p_ref_" + p, "P*_" + p, p, {"lw": 0.8, "ls": ":"}) for p in "abc"]),
            ("reactive power (var)", [("q_" + p, "Q_" + p, p, mid) for p in "abc"])])
    figure("voltages.png", "voltages",
           [("PCC voltage (V)", [("v_pcc_" + p, "v_pcc," + p, p, thin) for p in "abc"]),
            ("grid-emulator voltage (V)", [("v_grid_" + p, "v_grid," + p, p, thin) for p in "abc"])])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
