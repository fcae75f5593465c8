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
    the newest update, so a starved browser draws less often instead of falling behind); goal: every
    page still drawing in the last minute.
Exit 0 both goals met, 1 not (the numbers are printed either way), 2 bad arguments / setup.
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

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OPS_URL = "udpm://239.255.76.67:7668?ttl=0&recv_buf_size=16777216"


def frame_count(drv):
    try:
        return drv.execute_script("return window.svoc.frameCount")
    except Exception:   # noqa: BLE001 (a page that does not answer within the script timeout)
        return None


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


class RtRate(threading.Thread):
    def __init__(self, build):
        super().__init__(daemon=True)
        sys.path.insert(0, os.path.join(build, "lcm_types", "python"))
        import lcm
        from svoc_lcm import status_t
        self.status_t = status_t
        self.lc = lcm.LCM(OPS_URL)
        self.lc.subscribe("SVOC_STATUS_RT", self._on)
        self.points = []   # (wall s, sample)
        self.lock = threading.Lock()
        self.stop = threading.Event()

    def _on(self, ch, data):
        s = self.status_t.decode(data)
        with self.lock:
            self.points.append((time.time(), s.sample))

    def run(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(100)

    def rate(self, t0, t1):
        with self.lock:
            pts = [p for p in self.points if t0 <= p[0] <= t1]
        if len(pts) < 2:
            return float("nan")
        return (pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0])


def load_phase(drivers, console, rate, load_s, t_l0):
    """Console RSS every 10 s; every minute the pages' draws per second and svoc-rt's rate, printed."""
    rss, page_rates = [], []   # (t, KiB); per minute: frames drawn per s on each page (None: no answer)
    last = [(time.time(), frame_count(drv)) for drv in drivers]
    while time.time() < t_l0 + load_s:
        time.sleep(10.0)
        rss.append((time.time() - t_l0, rss_kb(console.pid)))
        if len(rss) % 6 == 0:
            now = [(time.time(), frame_count(drv)) for drv in drivers]
            rates = [None if c1 is None or c0 is None else round((c1 - c0) / (t1 - t0), 1)
                     for (t0, c0), (t1, c1) in zip(last, now)]
            last = now
            page_rates.append(rates)
            print(f"  {rss[-1][0]:5.0f} s: console RSS {rss[-1][1]} KiB, pages drawn/s {rates}, svoc-rt "
                  f"{rate.rate(time.time() - 60, time.time()):.0f} samples/s", flush=True)
    return rss, page_rates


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
        for _ in range(a.browsers):
            o = webdriver.ChromeOptions()
            for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                        "--window-size=1400,1400", "--no-first-run", "--disable-extensions"):
                o.add_argument(arg)
            o.binary_location = "/usr/bin/chromium"
            drv = webdriver.Chrome(service=Service("/usr/bin/chromedriver", popen_kw={"preexec_fn": lambda: os.sched_setaffinity(0, {int(c) for c in a.console_cpus.split(",")})}), options=o)
            drv.set_script_timeout(10)
            drv.get(f"http://127.0.0.1:8765/?token={token}")
            drivers.append(drv)
        t_l0 = time.time()
        rss, page_rates = load_phase(drivers, console, rate, a.load_s, t_l0)
        t_l1 = time.time()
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
              f"no answer {len(flat) - len(drawn)} of {len(flat)}; telemetry lost by the console: {lost}")
        print("console: " + open(os.path.join(d, "console.err")).read().strip().splitlines()[-1])
        ok = abs(ratio - 1.0) <= 0.05 and growth <= 2.0 and bool(counts) and all(c is not None and c > 0 for c in counts)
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
