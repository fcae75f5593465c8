"""CPU time of process trees from /proc, for the console's load test (scripts/console/load_test.py).

Why CPU seconds: on a shared machine a throughput ratio between phases moves with everybody else's
load, the CPU time a process tree used per wall second much less (it is what the tree itself asked
for). ``TreeCpu(root_pid)`` sums utime + stime of the root and every descendant (children of children:
chromium's renderers, its GPU and utility processes), each process counted from the first time it is
seen, so a process started during the window counts all its time in the window. Threads are part of
their process's figures. ``cpu_busy()`` is the per-CPU busy time of /proc/stat (everything on that CPU,
other work included) and ``affinity(pid)`` the CPUs a process may run on.

Pure functions over the text of /proc files (``parse_stat``, ``children_of``) so the tests can feed
them; ``proc`` is the folder (default /proc).
"""

import os
import re

CLK_TCK = os.sysconf("SC_CLK_TCK")


def parse_stat(text):
    """-> (pid, ppid, utime + stime in ticks) of one /proc/PID/stat line. The command name (field 2) is
    in parentheses and may contain spaces and ')': the fields after it start at the last ')'."""
    pid = int(text[:text.index(" ")])
    rest = text[text.rindex(")") + 2:].split()
    # rest[0] is field 3 (state): ppid is field 4, utime 14, stime 15
    return pid, int(rest[1]), int(rest[11]) + int(rest[12])


def snapshot(proc="/proc"):
    """-> {pid: (ppid, ticks)} of every process readable now."""
    out = {}
    for name in os.listdir(proc):
        if not name.isdigit():
            continue
        try:
            with open(os.path.join(proc, name, "stat")) as f:
                pid, ppid, ticks = parse_stat(f.read())
        except (OSError, ValueError, IndexError):
            continue   # gone meanwhile, or not ours to read
        out[pid] = (ppid, ticks)
    return out


def children_of(root, snap):
    """-> the set of root and all its descendants in a snapshot."""
    kids = {}
    for pid, (ppid, _) in snap.items():
        kids.setdefault(ppid, []).append(pid)
    tree, todo = set(), [root]
    while todo:
        p = todo.pop()
        if p in tree:
            continue
        tree.add(p)
        todo.extend(kids.get(p, ()))
    return tree


def process_kind(pid, proc="/proc"):
    """chromium's --type= of a process ('renderer', 'gpu-process', ...; chromium's zygote children
    rewrite their command line into one string, so it is searched, not split), 'browser' for
    chromium's main process, else the program's name."""
    try:
        with open(os.path.join(proc, str(pid), "cmdline"), "rb") as f:
            text = f.read().replace(b"\0", b" ").decode("utf-8", "replace")
    except OSError:
        return "?"
    m = re.search(r"--type=(\S+)", text)
    if m:
        return m.group(1)
    if "--renderer-client-id=" in text:
        return "renderer"
    prog = os.path.basename(text.split(" ", 1)[0]) if text else "?"
    return "browser" if "chrom" in prog and "driver" not in prog else prog


class TreeCpu:
    """CPU seconds used by the trees of some root processes since ``start()`` (or the last ``lap()``)."""

    def __init__(self, roots, proc="/proc"):
        self.roots = list(roots)
        self.proc = proc
        self.base = {}   # pid -> ticks at the start of the window (0 for one first seen later)

    def _tree(self, snap):
        tree = set()
        for r in self.roots:
            tree |= children_of(r, snap)
        return tree

    def start(self):
        snap = snapshot(self.proc)
        self.base = {p: snap[p][1] for p in self._tree(snap) if p in snap}

    def lap(self, by_kind=False):
        """-> CPU seconds since the window's start, summed (or {kind: seconds} with by_kind); starts
        the next window."""
        snap = snapshot(self.proc)
        used, kinds, base = 0, {}, {}
        for p in self._tree(snap):
            if p not in snap:
                continue
            ticks = snap[p][1]
            d = ticks - self.base.get(p, 0)
            base[p] = ticks
            used += d
            if by_kind:
                k = process_kind(p, self.proc)
                kinds[k] = kinds.get(k, 0) + d / CLK_TCK
        self.base = base
        return kinds if by_kind else used / CLK_TCK


def cpu_busy(proc="/proc"):
    """-> {cpu index: (busy s, total s)} from /proc/stat (busy: all but idle and iowait)."""
    out = {}
    with open(os.path.join(proc, "stat")) as f:
        for line in f:
            if not line.startswith("cpu") or line.startswith("cpu "):
                continue
            name, *vals = line.split()
            v = [int(x) for x in vals]
            total = sum(v[:8])   # user nice system idle iowait irq softirq steal (guest is in user)
            out[int(name[3:])] = ((total - v[3] - v[4]) / CLK_TCK, total / CLK_TCK)
    return out


def stray_threads(roots, allowed, proc="/proc"):
    """-> [(pid, tid, kind, thread name, cpus, CPU s used so far)] of every thread in the roots' trees
    that may run on a CPU outside `allowed` (taskset / sched_setaffinity are inherited by children and
    threads, unless a thread sets its own: this checks it)."""
    snap = snapshot(proc)
    tree = set()
    for r in roots:
        tree |= children_of(r, snap)
    out = []
    for pid in sorted(tree):
        try:
            tids = [int(t) for t in os.listdir(os.path.join(proc, str(pid), "task"))]
        except OSError:
            continue
        for tid in tids:
            try:
                cpus = os.sched_getaffinity(tid)
                if cpus <= set(allowed):
                    continue
                task = os.path.join(proc, str(pid), "task", str(tid))
                with open(os.path.join(task, "comm")) as f:
                    name = f.read().strip()
                with open(os.path.join(task, "stat")) as f:
                    ticks = parse_stat(f.read())[2]
            except (OSError, ValueError, IndexError):
                continue
            out.append((pid, tid, process_kind(pid, proc), name, sorted(cpus), ticks / CLK_TCK))
    return out


def pin_strays(roots, allowed, proc="/proc"):
    """Restricts every thread of the roots' trees that may run outside `allowed` to `allowed` (chromium's
    GPU process starts SwiftShader worker threads that pin themselves to single CPUs, CPU 0 among
    them). -> the threads it pinned, as stray_threads lists them."""
    pinned = []
    for st in stray_threads(roots, allowed, proc):
        try:
            os.sched_setaffinity(st[1], set(allowed))
            pinned.append(st)
        except OSError:
            pass   # gone meanwhile
    return pinned
