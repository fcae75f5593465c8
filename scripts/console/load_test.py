"""Load test of svoc-console (scripts/console_load.sh runs it inside scripts/netns.sh).

A lock-step HIL (svoc-plant + svoc-rt over LCM udpm, placement from config/svoc.toml: both on CPU 0)
runs throughout. Phases: BASE_S without the console, then svoc-console with N headless chromium pages
for LOAD_S, then BASE_S without again. The console and the browsers run on CPU 1 (taskset), where a
bench would put them: off svoc-rt's core. Measured:
  * svoc-rt's lock-step throughput (samples per wall second, from its own status_t heartbeat) in each
    phase; the loaded phase against the mean of the two unloaded ones (before and after, so a drift of
    the machine's other load cancels to first order). Goal: within 5 %.
  * svoc-console's resident size (VmRSS) every 10 s; growth from the first sample after WARMUP_S to the
    last. Goal: flat (within 2 %).
  * how often every page was drawn, per minute (the page draws at most once per animation frame with
    the newest update, so a starved browser draws less often instead of falling behind); goals: every
    page still drawing in the last minute, the median over pages and minutes >= 20 draws/s.
  * the CPU seconds per wall second of the console's process tree and of all the browsers' trees
    (chromedriver, chromium and every child: renderers, GPU / utility processes; by kind), each
    minute and from the warm-up to the end, and each CPU's busy share (/proc/stat: all the machine's
    work, so only meaningful on a quiet machine): what the console costs CPU 1, measured in a way the
    machine's other load distorts much less than a throughput ratio.
  * the points the pages' plots hold per redraw (all plots, all series) and the page's own draw time.
  * every thread of the console and the browsers may run only on --console-cpus (goal: none elsewhere).
Exit 0 all goals met, 1 not (the numbers are printed either way), 2 bad arguments / setup.
"""

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

from svoc_console import procstat, udpm

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OPS_URL = "udpm://239.255.76.67:7668?ttl=0&recv_buf_size=16777216"


PAGE_STATS = """const S = window.svoc; let pts = 0;
for (const k in S.data) if (k !== "t" && k !== "provisional") for (const a of S.data[k]) pts += a.length;
return {frames: S.frameCount, points: pts, draw_ms: S.drawMs ? S.drawMs.slice() : null,
        scope: S.scope ? Object.assign({}, S.scope.stats) : null};"""


def page_stats(drv):
    """-> {frames: drawn so far, points: plotted points now (all plots, all series), draw_ms: the page's
    own timing of its last draws, if it keeps one} or None (no answer within the script timeout)."""
    try:
        return drv.execute_script(PAGE_STATS)
    except Exception:   # noqa: BLE001 (a page that does not answer within the script timeout)
        return None


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


class RtRate(threading.Thread):
    """svoc-rt's sample counter from its status_t heartbeat, through the console's filtered receive path
    (udpm.py), so this process is not woken for every fragment of the full-rate telemetry in any phase."""

    def __init__(self, build):
        super().__init__(daemon=True)
        sys.path.insert(0, os.path.join(build, "lcm_types", "python"))
        from svoc_lcm import status_t
        self.status_t = status_t
        self.rx = udpm.Receiver(OPS_URL)
        self.points = []   # (wall s, sample)
        self.lock = threading.Lock()
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            for channel, data in self.rx.poll(0.1):
                if channel == "SVOC_STATUS_RT":
                    s = self.status_t.decode(data)
                    with self.lock:
                        self.points.append((time.time(), s.sample))

    def rate(self, t0, t1):
        with self.lock:
            pts = [p for p in self.points if t0 <= p[0] <= t1]
        if len(pts) < 2:
            return float("nan")
        return (pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0])


class Meters:
    """CPU seconds per wall second of the console's and the browsers' process trees (procstat.TreeCpu)
    and each CPU's busy share (/proc/stat, everybody's work on it), over one window."""

    def __init__(self, console_pid, browser_roots):
        self.server = procstat.TreeCpu([console_pid])
        self.browsers = procstat.TreeCpu(browser_roots)
        self.start()

    def start(self):
        self.t0 = time.time()
        self.server.start()
        self.browsers.start()
        self.busy0 = procstat.cpu_busy()

    def lap(self):
        """-> {server, browsers: CPU s/s; kinds: {chromium process kind: CPU s/s}; cpus: {cpu: busy
        share}} since start() or the last lap(); starts the next window."""
        dt = time.time() - self.t0
        srv = self.server.lap() / dt
        kinds = {k: v / dt for k, v in self.browsers.lap(by_kind=True).items()}
        busy1 = procstat.cpu_busy()
        cpus = {c: (busy1[c][0] - self.busy0[c][0]) / max(1e-9, busy1[c][1] - self.busy0[c][1]) for c in busy1 if c in self.busy0}
        self.t0, self.busy0 = time.time(), busy1
        return {"server": srv, "browsers": sum(kinds.values()), "kinds": kinds, "cpus": cpus, "s": dt}


def fmt_cpu(m):
    kinds = ", ".join(f"{k} {v:.3f}" for k, v in sorted(m["kinds"].items(), key=lambda kv: -kv[1]) if v >= 0.0005)
    cpus = ", ".join(f"CPU {c} {100 * v:.0f} %" for c, v in sorted(m["cpus"].items()))
    return (f"CPU s/s: server {m['server']:.3f}, browsers {m['browsers']:.3f} ({kinds}); busy (all work on the "
            f"machine): {cpus}")


def load_phase(drivers, console, rate, meters, load_s, warmup_s, t_l0, on_report, report_s=60.0):
    """Console RSS every 10 s; every report_s the pages' draws per second, svoc-rt's rate and the CPU
    used, printed. -> rss, per-report page rates, the CPU figures from warm-up to the end, the pages'
    points per redraw and their draw times (ms)."""
    rss, page_rates = [], []   # (t, KiB); per report: frames drawn per s on each page (None: no answer)
    last = [(time.time(), (page_stats(drv) or {}).get("frames")) for drv in drivers]
    t_rep = time.time()
    whole, points, draw_ms = None, [], []
    while time.time() < t_l0 + load_s:
        time.sleep(min(10.0, max(0.1, t_l0 + load_s - time.time())))
        rss.append((time.time() - t_l0, rss_kb(console.pid)))
        if whole is None and time.time() >= t_l0 + warmup_s:
            whole = Meters(console.pid, meters.browsers.roots)   # from the end of the warm-up to the end
            whole.frames0 = [(page_stats(drv) or {}).get("frames") for drv in drivers]
        if time.time() - t_rep >= report_s - 1.0 or time.time() >= t_l0 + load_s:
            stats = [page_stats(drv) for drv in drivers]
            now = [(time.time(), None if st is None else st["frames"]) for st in stats]
            rates = [None if c1 is None or c0 is None else round((c1 - c0) / (t1 - t0), 1)
                     for (t0, c0), (t1, c1) in zip(last, now)]
            last, t_rep = now, time.time()
            page_rates.append(rates)
            for st in stats:
                if st is not None:
                    points.append(st["points"])
                    draw_ms.extend(st["draw_ms"] or [])
            on_report()
            m = meters.lap()
            print(f"  {rss[-1][0]:5.0f} s: console RSS {rss[-1][1]} KiB, pages drawn/s {rates}, svoc-rt "
                  f"{rate.rate(time.time() - m['s'], time.time()):.0f} samples/s; {fmt_cpu(m)}", flush=True)
    whole = whole or meters
    cpu = whole.lap()
    frames1 = [(page_stats(drv) or {}).get("frames") for drv in drivers]
    counted = [(f1 - f0) for f0, f1 in zip(getattr(whole, "frames0", []), frames1) if f0 is not None and f1 is not None]
    # all pages' draws per second over the same window, and the browsers' CPU per draw (ms): the cost of
    # one page draw, which another load on the CPU changes much less than how often a page gets to draw
    cpu["draws"] = sum(counted) / cpu["s"] if counted else float("nan")
    cpu["ms_per_draw"] = 1000.0 * cpu["browsers"] / cpu["draws"] if counted and cpu["draws"] > 0 else float("nan")
    return rss, page_rates, cpu, points, draw_ms


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default=os.path.join(REPO, "build"))
    ap.add_argument("--browsers", type=int, default=4)
    ap.add_argument("--load-s", type=float, default=600.0)
    ap.add_argument("--base-s", type=float, default=120.0)
    ap.add_argument("--warmup-s", type=float, default=60.0)
    ap.add_argument("--console-cpus", default="1")
    a = ap.parse_args()
    if os.environ.get("SVOC_NETNS") != "1":
        print("console load test: run inside scripts/netns.sh (scripts/console_load.sh does)", file=sys.stderr)
        return 2
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    d = tempfile.mkdtemp(prefix="svoc_console_load_")
    b = a.build
    key = os.path.join(d, "ops.key")
    subprocess.run([f"{b}/rt_app/app/svoc-fault", "keygen", key], check=True, stdout=subprocess.DEVNULL)
    env = dict(os.environ, SVOC_KEY_FILE=key)
    sc = os.path.join(REPO, "scenarios", "hil", "console_steady.toml")
    total_s = 2 * a.base_s + a.load_s + 120
    steps = str(int(total_s * 60000))   # more than the run can reach; stopped by time
    procs = []
    logs = open(os.path.join(d, "hil.out"), "w")
    procs.append(subprocess.Popen([f"{b}/plant_hil/app/svoc-plant", "-q", "-s", sc, "--steps", steps], env=env,
                                  stdout=logs, stderr=subprocess.STDOUT))
    procs.append(subprocess.Popen([f"{b}/rt_app/app/svoc-rt", "-q", "-s", sc, "--steps", steps], env=env,
                                  stdout=logs, stderr=subprocess.STDOUT))
    rate = RtRate(b)
    rate.start()
    rc = 1
    console, drivers = None, []
    try:
        time.sleep(5.0)
        t_b0 = time.time()
        time.sleep(a.base_s)
        t_b1 = time.time()
        print(f"before: svoc-rt {rate.rate(t_b0, t_b1):.0f} samples/s", flush=True)
        token = os.urandom(24).hex()
        tf = os.path.join(d, "token")
        with open(os.open(tf, os.O_WRONLY | os.O_CREAT, 0o600), "w") as f:
            f.write(token)
        taskset = ["taskset", "-c", a.console_cpus]
        console = subprocess.Popen(taskset + [os.path.join(REPO, "scripts", "svoc-console"), "--token-file", tf,
                                              "--runs", d, "--types", f"{b}/lcm_types/python",
                                              "--fault-bin", f"{b}/rt_app/app/svoc-fault", "--sim-bin", f"{b}/rt_app/app/svoc-sim"],
                                   env=env, stdout=subprocess.DEVNULL, stderr=open(os.path.join(d, "console.err"), "w"))
        time.sleep(3.0)
        roots = []
        cpus = {int(c) for c in a.console_cpus.split(",")}
        for _ in range(a.browsers):
            o = webdriver.ChromeOptions()
            # --disable-software-rasterizer: no SwiftShader in the GPU process (its worker threads pin
            # themselves to CPU 0); drawing and compositing stay software, at the same CPU per draw
            for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-software-rasterizer",
                        "--disable-dev-shm-usage", "--window-size=1400,1400", "--no-first-run", "--disable-extensions"):
                o.add_argument(arg)
            o.binary_location = "/usr/bin/chromium"
            drv = webdriver.Chrome(service=Service("/usr/bin/chromedriver", popen_kw={"preexec_fn": lambda: os.sched_setaffinity(0, cpus)}), options=o)
            drv.set_script_timeout(10)
            roots.append(drv.service.process.pid)   # chromedriver: chromium and all its processes are below it
            drv.get(f"http://127.0.0.1:8765/?token={token}")
            drivers.append(drv)
        # a thread that pins itself outside the console's CPUs (chromium's SwiftShader workers did, on
        # CPU 0) is moved to them (here and at every report, for threads started later) and listed
        pinned = procstat.pin_strays([console.pid] + roots, cpus)
        t_l0 = time.time()
        def repin():
            pinned.extend(p for p in procstat.pin_strays([console.pid] + roots, cpus) if p not in pinned)
        rss, page_rates, cpu, points, draw_ms = load_phase(drivers, console, rate, Meters(console.pid, roots),
                                                           a.load_s, a.warmup_s, t_l0, repin)
        t_l1 = time.time()
        repin()
        stray = procstat.stray_threads([console.pid] + roots, cpus)
        counts = page_rates[-1] if page_rates else []
        try:
            lost = drivers[0].execute_script("return document.getElementById('tlost').textContent")
        except Exception as e:   # noqa: BLE001 (reported, not fatal)
            lost = f"(no answer: {type(e).__name__})"
        for drv in drivers:
            try:
                drv.quit()
            except Exception:   # noqa: BLE001
                pass
        console.send_signal(signal.SIGINT)
        console.wait(timeout=20)
        time.sleep(5.0)
        t_a0 = time.time()
        time.sleep(a.base_s)
        t_a1 = time.time()
        r_before, r_load, r_after = rate.rate(t_b0, t_b1), rate.rate(t_l0, t_l1), rate.rate(t_a0, t_a1)
        r_base = (r_before + r_after) / 2.0
        ratio = r_load / r_base
        ref = next((r for t, r in rss if t >= a.warmup_s), rss[0][1])
        growth = (rss[-1][1] - ref) * 100.0 / ref
        print(f"svoc-rt lock-step throughput: before {r_before:.0f}, with console + {a.browsers} pages {r_load:.0f}, "
              f"after {r_after:.0f} samples/s; loaded / mean(before, after) = {ratio:.3f} (goal 0.95 .. 1.05)")
        print(f"svoc-console RSS: first {rss[0][1]} KiB, after {a.warmup_s:.0f} s warm-up {ref} KiB, last {rss[-1][1]} KiB, "
              f"max {max(r for _, r in rss)} KiB over {a.load_s:.0f} s: growth {growth:.2f} % (goal <= 2 %)")
        flat = [r for rates in page_rates for r in rates]
        drawn = [r for r in flat if r is not None]
        print(f"pages drawn/s, per minute and page: {page_rates} (updates sent 25/s); median "
              f"{statistics.median(drawn) if drawn else float('nan'):.1f}, min {min(drawn) if drawn else float('nan'):.1f}, "
              f"no answer {len(flat) - len(drawn)} of {len(flat)} (goal: median >= 20); telemetry lost by the console: {lost}")
        print(f"CPU used from the {a.warmup_s:.0f} s warm-up to the end ({cpu['s']:.0f} s): {fmt_cpu(cpu)}; console + "
              f"pages together {cpu['server'] + cpu['browsers']:.3f} CPU s/s = {100 * (cpu['server'] + cpu['browsers']):.0f} % "
              f"of one CPU (on CPU {a.console_cpus}); the pages drew {cpu['draws']:.1f} times/s together: "
              f"{cpu['ms_per_draw']:.1f} ms of browser CPU per page draw")
        print(f"points per redraw (all plots, all series): median {statistics.median(points) if points else float('nan'):.0f}"
              f" (max {max(points) if points else float('nan')}); page draw time "
              + (f"median {statistics.median(draw_ms):.2f} ms, p90 {sorted(draw_ms)[int(0.9 * len(draw_ms))]:.2f} ms "
                 f"({len(draw_ms)} draws)" if draw_ms else "not measured by this page"))
        names = sorted({f"{k} {n} (CPU {','.join(map(str, c))}, {s:.2f} CPU s)" for p, t, k, n, c, s in pinned})
        print(f"threads that had pinned themselves outside CPU {a.console_cpus}, moved there: {len(pinned)} "
              f"({'; '.join(names) or 'none'}); still outside at the end (goal: none): "
              + (", ".join(f"{k} pid {p} thread {n} ({t}) on CPU {c}, {s:.2f} CPU s" for p, t, k, n, c, s in stray[-10:])
                 if stray else "none"))
        print("console: " + open(os.path.join(d, "console.err")).read().strip().splitlines()[-1])
        ok = (abs(ratio - 1.0) <= 0.05 and growth <= 2.0 and bool(counts) and all(c is not None and c > 0 for c in counts)
              and bool(drawn) and statistics.median(drawn) >= 20.0 and not stray)
        print("PASS" if ok else "FAIL")
        rc = 0 if ok else 1
    finally:
        for drv in drivers:
            try:
                drv.quit()
            except Exception:   # noqa: BLE001 (already gone)
                pass
        if console is not None and console.poll() is None:
            console.send_signal(signal.SIGINT)
            console.wait(timeout=20)
        rate.stop.set()
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    return rc


if __name__ == "__main__":
    sys.exit(main())
