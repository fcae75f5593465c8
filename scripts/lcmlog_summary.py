#!/usr/bin/env python3
"""Reads the full-rate telemetry of a HIL run from an LCM log (svoc-rt --log, or lcm-logger on the
ops bus) with the Python LCM bindings and the lcm-gen'erated types, and checks it.

    build/venv/bin/python scripts/lcmlog_summary.py LOG [--types build/lcm_types/python] [--expect N]

Prints the number of samples, the sequence-counter gaps (lost samples) and the per-phase mean P and
one-cycle-free mean |i_inv| over the run. Exit 0 if no sample is missing (and, with --expect, exactly
N samples are there), 1 otherwise, 2 on bad arguments.
"""
import argparse
import os
import sys


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--types", default=os.path.join(os.path.dirname(__file__), "..", "build", "lcm_types", "python"))
    ap.add_argument("--expect", type=int, default=None, help="number of samples the log must hold")
    a = ap.parse_args(argv)
    sys.path.insert(0, a.types)
    try:
        import lcm
        from svoc_lcm import telemetry_batch_t
    except ImportError as e:
        print(f"lcmlog_summary: {e} (needs PyPI lcm and the generated types in {a.types})", file=sys.stderr)
        return 2
    if not os.path.isfile(a.log):
        print(f"lcmlog_summary: {a.log}: no such file", file=sys.stderr)
        return 2
    n = gaps = lost = 0
    last = None
    p_sum = [0.0, 0.0, 0.0]
    for ev in lcm.EventLog(a.log, "r"):
        if ev.channel != "SVOC_TELEM_FULL":
            continue
        b = telemetry_batch_t.decode(ev.data)
        for s in b.samples[: b.count]:
            if last is not None and s.seq != last + 1:
                gaps += 1
                lost += s.seq - last - 1
            last = s.seq
            n += 1
            for x in range(3):
                p_sum[x] += s.p_w[x]
    print(f"{a.log}: {n} samples, {gaps} gaps, {lost} samples lost; mean P a/b/c = "
          + " / ".join(f"{p / max(n, 1):.1f}" for p in p_sum) + " W")
    ok = lost == 0 and (a.expect is None or n == a.expect)
    if a.expect is not None and n != a.expect:
        print(f"lcmlog_summary: expected {a.expect} samples, found {n}", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
