#!/usr/bin/env python3
"""Per-sample cost of the board core on a Cortex-M4F from QEMU's instruction trace.

Usage: board_core_cycles.py TRACE DISASSEMBLY BUDGET_CYCLES
  TRACE: qemu-system-arm -singlestep -d exec,nochain log (one line per executed instruction:
         "Trace 0: 0x... [cs_base/PC/flags/cflags] symbol")
  DISASSEMBLY: arm-none-eabi-objdump -d of the same image (PC -> instruction and its size)
Each sample is the instructions executed between BenchBegin's return and the call of BenchEnd (bench.cpp);
the first half of the samples is the per-sample mode, the second half the split; RetuneBegin / RetuneEnd
bracket the QSG retune the main loop runs (reported as its own cost and as load, not as a sample). Cycles: every
instruction weighted with the Cortex-M4 / FPv4-SP timings (ARM Cortex-M4 TRM, instruction set
summary and FPU instruction timings), pessimistically: every load / store 2 cycles (no pipelining of
successive loads), a taken branch 1 + 3 (pipeline refill, the worst P), IT 1 (no folding), LDM / STM /
PUSH / POP 1 + N, VLDM / VSTM / VPUSH / VPOP 1 + N, VMLA family 3, VDIV / VSQRT 14, MLA / MLS 2,
SDIV / UDIV 12; code in zero-wait-state memory (SRAM, or flash behind the STM32F4's ART accelerator
on a hit). Plus the interrupt's entry and exit, 12 + 12 cycles, and lazy FP context stacking, 17.
Exit 0 when the worst sample fits BUDGET_CYCLES, 1 otherwise (or when the trace is unusable).
"""
import re
import sys

IRQ_OVERHEAD = 12 + 12 + 17
BRACKET = 2  # the instructions of the bracket in each count: "movs r0, #mode" and "bl BenchEnd"


def load_disassembly(path):
    ins = {}
    pat = re.compile(r"^\s*([0-9a-f]+):\s+((?:[0-9a-f]{4}\s)+)\s*(\S+)\s*(.*)$")
    with open(path) as f:
        for line in f:
            m = pat.match(line)
            if m:
                addr = int(m.group(1), 16)
                size = 2 * len(m.group(2).split())
                ins[addr] = (m.group(3), m.group(4), size)
    return ins


def reg_count(ops):
    m = re.search(r"\{([^}]*)\}", ops)
    if not m:
        return 1
    n = 0
    for part in m.group(1).split(","):
        part = part.strip()
        r = re.match(r"([rsd])(\d+)-[rsd](\d+)", part)
        k = int(r.group(3)) - int(r.group(2)) + 1 if r else 1
        n += 2 * k if part.startswith("d") else k
    return n


BRANCH = re.compile(r"^(b|bl|bx|blx|cbz|cbnz|b(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al))$")


def cycles(mn, ops, taken):
    m = mn.split(".")[0]
    if BRANCH.match(m):
        return 4 if taken else 1
    if m in ("pop", "ldmia", "ldm") and "pc" in ops:
        return 1 + reg_count(ops) + 3
    if m in ("push", "pop", "stmia", "stmdb", "ldmia", "ldmdb", "ldm", "stm"):
        return 1 + reg_count(ops)
    if m in ("vpush", "vpop", "vldmia", "vstmia", "vldmdb", "vstmdb", "vldm", "vstm"):
        return 1 + reg_count(ops)
    if m in ("ldrd", "strd"):
        return 3
    if m.startswith("ldr") or m.startswith("str") or m in ("vldr", "vstr"):
        return 2
    if m in ("vdiv", "vsqrt") or m.startswith("vdiv") or m.startswith("vsqrt"):
        return 14
    if re.match(r"^v(n?ml[as]|f?n?m[as]|fma|fms|fnma|fnms)", m):
        return 3
    if m in ("mla", "mls"):
        return 2
    if m in ("sdiv", "udiv"):
        return 12
    return 1


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    ins = load_disassembly(sys.argv[2])
    budget = int(sys.argv[3])
    pcs, syms = [], []
    pat = re.compile(r"^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/[0-9a-f]+\]\s*(\S*)")
    with open(sys.argv[1]) as f:
        for line in f:
            m = pat.match(line)
            if m:
                pcs.append(int(m.group(1), 16))
                syms.append(m.group(2))
    segments = {"Bench": [], "Retune": [], "Codec": []}  # (instructions, cycles) between <name>Begin and <name>End
    k, n = 0, len(pcs)
    while k < n:
        name = syms[k][:-5] if syms[k].endswith("Begin") else None
        if name not in segments:
            k += 1
            continue
        begin = syms[k]
        while k < n and syms[k] == begin:
            k += 1
        count, cyc, unknown = 0, 0, 0
        while k < n and syms[k] != name + "End":
            pc = pcs[k]
            if pc not in ins:
                unknown += 1
                mn, ops, size = "?", "", 2
            else:
                mn, ops, size = ins[pc]
            taken = k + 1 < n and pcs[k + 1] != pc + size
            count += 1
            cyc += cycles(mn, ops, taken)
            k += 1
        if unknown:
            print(f"board_core_cycles: {unknown} traced PCs not in the disassembly")
            return 1
        segments[name].append((count - BRACKET, cyc - BRACKET))
    samples = segments["Bench"]
    if len(samples) < 2 or len(samples) % 2:
        print(f"board_core_cycles: {len(samples)} bracketed samples in the trace (expected an even number > 0)")
        return 1
    half = len(samples) // 2
    ok = True
    total = sum(1 for _ in pcs)
    print(f"board_core_cycles: {total} instructions traced, {len(samples)} samples")
    for name, part in (("per-sample mode", samples[:half]), ("split (9 QSGs, inner loops, modulator)", samples[half:])):
        ins_n = [s[0] for s in part]
        cyc_n = [s[1] for s in part]
        worst = max(cyc_n) + IRQ_OVERHEAD
        top = sorted(range(len(part)), key=lambda j: -cyc_n[j])[:4]
        typical = sorted(cyc_n)[len(cyc_n) // 2]
        share = 100.0 * worst / 8400.0
        print(f"  {name}: {len(part)} samples; instructions per sample mean {sum(ins_n) / len(ins_n):.0f}, "
              f"max {max(ins_n)}; weighted cycles mean {sum(cyc_n) / len(cyc_n):.0f}, max {max(cyc_n)}; "
              f"worst + interrupt entry/exit ({IRQ_OVERHEAD}) = {worst} cycles = {share:.1f} % of the 50 us "
              f"sample at 168 MHz (budget {budget} = 25 %); at 1.5 cycles per instruction the max would be "
              f"{1.5 * max(ins_n) + IRQ_OVERHEAD:.0f}")
        print(f"    median {typical} cycles; the costliest samples (index: instructions / cycles): " +
              ", ".join(f"{j}: {ins_n[j]} / {cyc_n[j]}" for j in top))
        ok = ok and worst <= budget
    rt = segments["Retune"]
    if rt:
        split = samples[half:]
        mean_split = sum(s[1] for s in split) / len(split)
        per_ref = max(s[1] for s in rt)
        load = (mean_split + IRQ_OVERHEAD + per_ref / 17.0) / 8400.0 * 100.0
        print(f"  QSG retune (main loop, per reference whose omega moved): {len(rt)} runs, max {max(s[0] for s in rt)} "
              f"instructions / {per_ref} weighted cycles; split CPU load with a retune at every reference "
              f"(every 17 samples): {load:.1f} % (mean sample + interrupt + retune / 17)")
    cd = segments["Codec"]
    if cd:
        # The split frame codec runs once per exchange outside the sample interrupt (the CAN RX
        # interrupt / main loop, like the retune): reported as its cost and as CPU load at the
        # exchange dividers of docs/BOARD_PROTOCOL.md section 9.6 (FD 2/8: 5, FD 1/5: 8, classic 1M: 39).
        split = samples[half:]
        mean_split = sum(s[1] for s in split) / len(split) + IRQ_OVERHEAD
        codec = max(s[1] for s in cd)
        retune = max(s[1] for s in rt) if rt else 0
        loads = ", ".join(f"/ {d}: {(mean_split + (codec + retune) / d) / 8400.0 * 100.0:.1f} %" for d in (5, 8, 39))
        print(f"  split frame codec per exchange (classic: decode 5 reference frames, encode 6 measurement frames; "
              f"outside the sample interrupt): {len(cd)} runs, max {max(s[0] for s in cd)} instructions / {codec} "
              f"weighted cycles; split CPU load (mean sample + interrupt + (codec + retune) / divider) at 20 kHz {loads}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
