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

    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for p in "abc":
        ax[0].plot(t, d["i_inv_" + p], color=COLORS[p], lw=0.6, label="i_inv," + p)
        ax[1].plot(t, d["irms_" + p], color=COLORS[p], lw=1.0, label="phase " + p)
    ax[1].axhline(10.0, color="k", lw=0.8, ls=":", label="Imax = 10 A rms")
    ax[0].set_ylabel("inverter current (A)")
    ax[1].set_ylabel("one-cycle rms (A)")
    ax[1].set_xlabel("time (s)")
    for x in ax:
        mark(x, evs)
        x.grid(alpha=0.3)
        x.legend(loc="upper right", fontsize=8, ncol=4)
    fig.suptitle(title + ": individual phase currents")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out_dir, "currents.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for p in "abc":
        ax[0].plot(t, d["p_" + p], color=COLORS[p], lw=1.0, label="P_" + p)
        ax[0].plot(t, d["p_ref_" + p], color=COLORS[p], lw=0.8, ls=":")
        ax[1].plot(t, d["q_" + p], color=COLORS[p], lw=1.0, label="Q_" + p)
    ax[0].set_ylabel("active power (W)")
    ax[1].set_ylabel("reactive power (var)")
    ax[1].set_xlabel("time (s)")
    for x in ax:
        mark(x, evs)
        x.grid(alpha=0.3)
        x.legend(loc="upper right", fontsize=8, ncol=3)
    fig.suptitle(title + ": per-phase power (one-cycle values; dotted: P*)")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out_dir, "power.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for p in "abc":
        ax[0].plot(t, d["v_pcc_" + p], color=COLORS[p], lw=0.6, label="v_pcc," + p)
        ax[1].plot(t, d["v_grid_" + p], color=COLORS[p], lw=0.6, label="v_grid," + p)
    ax[0].set_ylabel("PCC voltage (V)")
    ax[1].set_ylabel("grid-emulator voltage (V)")
    ax[1].set_xlabel("time (s)")
    for x in ax:
        mark(x, evs)
        x.grid(alpha=0.3)
        x.legend(loc="upper right", fontsize=8, ncol=3)
    fig.suptitle(title + ": voltages")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out_dir, "voltages.png"), dpi=110)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
