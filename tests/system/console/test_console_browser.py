"""Integration tests of svoc-console: Debian's headless chromium (through chromedriver and Selenium)
drives the page against a running lock-step HIL, svoc-plant + svoc-rt over LCM udpm as
scripts/demo.sh starts them. Run inside scripts/netns.sh (each test its own private namespace, so the
port and the multicast groups are its own). This process also listens on the ops bus itself, to hold
the page against the telemetry. Screenshots: BUILD/tests/system/console/artifacts/<test>.png.

  scripts/netns.sh env PYTHONPATH=scripts/console:tests/system/console build/venv/bin/python -m unittest \
      test_console_browser.Console.test_LiveValuesMatchTheTelemetryWithinOneUpdate
Environment: SVOC_BUILD (default build), SVOC_CONSOLE_ARTIFACTS.
"""

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import urllib.error
import urllib.request

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
BUILD = os.path.abspath(os.environ.get("SVOC_BUILD", os.path.join(REPO, "build")))
ARTIFACTS = os.environ.get("SVOC_CONSOLE_ARTIFACTS", os.path.join(BUILD, "tests", "system", "console", "artifacts"))
ASSETS = os.environ.get("SVOC_CONSOLE_ASSETS", os.path.join(REPO, "build", "console_web", "node_modules", "uplot", "dist"))
SCENARIO = os.path.join(REPO, "scenarios", "hil", "console_steady.toml")
OPS_URL = "udpm://239.255.76.67:7668?ttl=0&recv_buf_size=16777216"
PORT = 8765
V_NOM = 50.0          # [plant] grid_v_rms
UPDATE_HZ = 25.0      # svoc-console's default page rate
STEPS = 4_000_000     # lock-step samples: more than any test runs; every test stops the processes itself

sys.path.insert(0, os.path.join(BUILD, "lcm_types", "python"))
import lcm  # noqa: E402
from svoc_lcm import status_t, telemetry_t  # noqa: E402
from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402


class OpsRecorder(threading.Thread):
    """The test's own view of the ops bus: every SVOC_TELEM sample with its receive time, and the newest
    status of each process."""

    def __init__(self):
        super().__init__(daemon=True)
        self.lc = lcm.LCM(OPS_URL)
        self.lock = threading.Lock()
        self.telem = {}        # sample -> telemetry_t
        self.rx = []           # (receive wall ms, sample), in order
        self.status = {}
        self.stop = threading.Event()
        self.lc.subscribe("SVOC_TELEM", self._telem)
        self.lc.subscribe("SVOC_STATUS_PLANT", lambda c, d: self._status("plant", d))
        self.lc.subscribe("SVOC_STATUS_RT", lambda c, d: self._status("rt", d))

    def _telem(self, channel, data):
        m = telemetry_t.decode(data)
        m.limiting, m.faulty = list(m.limiting), list(m.faulty)   # boolean arrays decode as one-shot maps
        now = time.time() * 1000.0
        with self.lock:
            self.telem[m.sample] = m
            self.rx.append((now, m.sample))

    def _status(self, role, data):
        with self.lock:
            self.status[role] = status_t.decode(data)

    def run(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(50)

    def newest_sample_at(self, wall_ms):
        """The newest sample this process had received by wall_ms (None before the first)."""
        with self.lock:
            rx = list(self.rx)
        lo, hi, best = 0, len(rx) - 1, None
        while lo <= hi:
            mid = (lo + hi) // 2
            if rx[mid][0] <= wall_ms:
                best = rx[mid][1]
                lo = mid + 1
            else:
                hi = mid - 1
        return best

    def sample_rate(self, seconds=2.0):
        """Telemetry samples (controller sample numbers) per wall second over the last `seconds`."""
        with self.lock:
            rx = list(self.rx)
        t_end = rx[-1][0]
        recent = [r for r in rx if r[0] >= t_end - seconds * 1000.0]
        return (recent[-1][1] - recent[0][1]) / ((recent[-1][0] - recent[0][0]) / 1000.0)


def wait_for(pred, timeout_s, what):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        v = pred()
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


class ConsoleBench(unittest.TestCase):
    """The bench every test starts: HIL (unless HIL = False), svoc-console, a headless chromium on it."""
    HIL = True   # a lock-step HIL behind the console

    def console_args(self):
        return []

    def setUp(self):
        self.assertEqual(os.environ.get("SVOC_NETNS"), "1", "run inside scripts/netns.sh")
        self.dir = tempfile.mkdtemp(prefix="svoc_console_test_")
        self.procs = {}
        self.driver = None
        self.addCleanup(self.cleanup)
        self.key = os.path.join(self.dir, "ops.key")
        subprocess.run([self.bin("rt_app/app/svoc-fault"), "keygen", self.key], check=True, stdout=subprocess.DEVNULL)
        # svoc-fault's rate-limit history (real targets) in the test's folder, not the user's
        self.env = dict(os.environ, SVOC_KEY_FILE=self.key, XDG_STATE_HOME=self.dir)
        self.token = "t" * 16 + os.urandom(16).hex()
        self.token_file = os.path.join(self.dir, "token")
        with open(os.open(self.token_file, os.O_WRONLY | os.O_CREAT, 0o600), "w") as f:
            f.write(self.token)
        self.ops = OpsRecorder()
        self.ops.start()   # stopped in cleanup()
        if self.HIL:
            self.start_plant()
            self.start_rt()
        self.start("console", [os.path.join(REPO, "scripts", "svoc-console"), "--port", str(PORT), "--token-file",
                               self.token_file, "--runs", self.dir, "--types", os.path.join(BUILD, "lcm_types", "python"),
                               "--fault-bin", self.bin("rt_app/app/svoc-fault"), "--sim-bin", self.bin("rt_app/app/svoc-sim"),
                               "--assets", ASSETS, *self.console_args()])
        wait_for(lambda: self.http("/api/info", headers={"Authorization": "Bearer " + self.token})[0] == 200, 20,
                 "svoc-console to serve")
        if self.HIL:
            wait_for(lambda: len(self.ops.rx) > 100, 30, "telemetry on the ops bus")
        opts = webdriver.ChromeOptions()
        for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                  "--window-size=1400,1500", "--no-first-run", "--disable-extensions", "--disable-background-networking"):
            opts.add_argument(a)
        opts.binary_location = "/usr/bin/chromium"
        self.driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
        self.driver.set_script_timeout(30)
        self.driver.get(f"http://127.0.0.1:{PORT}/?token={self.token}")
        if self.HIL:
            wait_for(lambda: self.js("return window.svoc && window.svoc.frames.length > 10"), 30, "the page's first frames")
        else:
            wait_for(lambda: self.js("return window.svoc && window.svoc.info !== null"), 30, "the page")

    def cleanup(self):
        """Registered first in setUp: runs even when setUp fails half-way (unlike tearDown)."""
        os.makedirs(ARTIFACTS, exist_ok=True)
        if getattr(self, "driver", None):
            try:
                self.driver.save_screenshot(os.path.join(ARTIFACTS, self.id().split(".")[-1].replace("test_", "") + ".png"))
            finally:
                self.driver.quit()
        for name, p in list(self.procs.items()):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for name, p in list(self.procs.items()):
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if getattr(self, "ops", None):
            self.ops.stop.set()

    # ---- helpers ---------------------------------------------------------------------------------
    def bin(self, rel):
        return os.path.join(BUILD, rel)

    def start(self, name, argv):
        with open(os.path.join(self.dir, name + ".out"), "a") as out:
            self.procs[name] = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=self.env, cwd=REPO)

    def start_plant(self):
        self.start("plant", [self.bin("plant_hil/app/svoc-plant"), "-q", "-s", SCENARIO, "--steps", str(STEPS)])

    def start_rt(self):
        self.start("rt", [self.bin("rt_app/app/svoc-rt"), "-q", "-s", SCENARIO, "--steps", str(STEPS)])

    def js(self, script, *args):
        return self.driver.execute_script(script, *args)

    def http(self, path, method="GET", body=None, headers=None):
        req = urllib.request.Request(f"http://127.0.0.1:{PORT}{path}", method=method, data=body, headers=headers or {})
        try:
            with urllib.request.urlopen(req, timeout=10) as r:
                return r.status, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.read()
        except (urllib.error.URLError, ConnectionError):
            return 0, b""

    def plant_events_applied(self):
        with self.ops.lock:
            s = self.ops.status.get("plant")
        return None if s is None else s.grid_events_applied

    def message(self):
        return self.driver.find_element(By.ID, "message").text

    def click(self, element_id):
        self.driver.find_element(By.ID, element_id).click()

    def set_value(self, element_id, text):
        el = self.driver.find_element(By.ID, element_id)
        el.clear()
        el.send_keys(text)

    def wait_command_done(self, n_before, timeout_s=60):
        return wait_for(lambda: self.js("const c = window.svoc.commands; return c.length > arguments[0] ? c[c.length-1] : null",
                                        n_before), timeout_s, "the command's answer")

    def assert_live_matches_telemetry(self, frames):
        """Every rendered frame shows the telemetry of its sample, to the page's precision."""
        compared = 0
        for f in frames:
            m = self.ops.telem.get(f["sample"])
            if m is None:
                continue   # lost by this process's own subscriber (UDP): nothing to compare with
            compared += 1
            for key, field, digits in (("p", "p_w", 1), ("q", "q_var", 1), ("i", "i_inv_rms_a", 3),
                                       ("vpcc", "v_pcc_rms_v", 2)):
                for k in range(3):
                    self.assertAlmostEqual(f["live"][key][k], getattr(m, field)[k], delta=1e-9,
                                           msg=f"{key}[{k}] at sample {f['sample']}")
            self.assertAlmostEqual(f["live"]["fosc"], m.freq_hz, delta=1e-12)
            self.assertEqual(f["live"]["limiting"], [bool(x) for x in m.limiting])
            self.assertEqual(f["live"]["faulty"], [bool(x) for x in m.faulty])
            self.assertEqual(f["live"]["mode"], m.mode)
        self.assertGreater(compared, 0.9 * len(frames), "the test's subscriber missed most samples")
        return compared

    def rendered_frames(self, n):
        return self.js("return window.svoc.frames.slice(-arguments[0])", n)

    def dom_live(self):
        """The live table as shown, and the frame it shows, read in one script (no frame in between)."""
        return self.js("""const f = window.svoc.frames[window.svoc.frames.length - 1];
            const t = (id) => document.getElementById(id).textContent;
            const r = {frame: f, sample: t('live-sample')};
            for (const p of ['a','b','c']) for (const k of ['p','q','i','vpcc','vgrid']) r[k + '-' + p] = t('live-' + k + '-' + p);
            r.fosc = t('live-fosc'); r.mode = t('live-mode'); return r;""")



class Console(ConsoleBench):
    def test_LiveValuesMatchTheTelemetryWithinOneUpdate(self):
        received0, t0 = self.js("return window.svoc.framesReceived"), time.monotonic()
        time.sleep(4.0)
        received = (self.js("return window.svoc.framesReceived") - received0) / (time.monotonic() - t0)
        frames = self.rendered_frames(100)
        n = self.assert_live_matches_telemetry(frames)
        # what is on screen is the newest frame, formatted
        d = self.dom_live()
        self.assertEqual(int(d["sample"]), d["frame"]["sample"])
        for k, key, digits in ((0, "p", 1), (1, "q", 1), (2, "i", 3), (0, "vpcc", 2)):
            p = "abc"[k]
            self.assertAlmostEqual(float(d[f"{key}-{p}"]), d["frame"]["live"][key][k], delta=0.5 * 10 ** -digits + 1e-9)
        self.assertAlmostEqual(float(d["fosc"]), d["frame"]["live"]["fosc"], delta=0.0005 + 1e-9)
        # within one update: at the moment each frame was rendered, the newest sample this process had
        # received was at most one update period (1/25 s of the measured sample rate) newer
        rate = self.ops.sample_rate()
        per_update = rate / UPDATE_HZ
        lags = []
        for f in frames:
            newest = self.ops.newest_sample_at(f["render_ms"])
            if newest is not None:
                lags.append((newest - f["sample"]) / per_update)
        med = statistics.median(lags)
        worst = max(lags)
        intervals = [b["render_ms"] - a["render_ms"] for a, b in zip(frames, frames[1:])]
        med_interval = statistics.median(intervals)
        print(f"compared {n} frames; lock-step {rate:.0f} samples/s; lag behind the bus in updates: median "
              f"{med:.2f}, max {worst:.2f}; updates received {received:.1f}/s; drawn every {med_interval:.1f} ms "
              "(median; the page draws the newest update once per animation frame, as often as the CPU allows)",
              file=sys.stderr)
        self.assertLessEqual(med, 1.0)
        self.assertGreaterEqual(received, 20.0)   # the page gets >= 20 updates/s (the console sends 25/s)

    def test_AFaultInjectedFromThePageReachesThePlantAndShowsInThePlots(self):
        applied0 = wait_for(lambda: self.plant_events_applied() is not None and [self.plant_events_applied()], 10,
                            "plant status")[0]
        self.set_value("sag-residual", "0.1")
        self.set_value("sag-for", "1.0")
        n0 = self.js("return window.svoc.commands.length")
        t_page0 = self.js("return window.svoc.frames[window.svoc.frames.length-1].live.t_s")
        self.click("btn-sag")
        res = self.wait_command_done(n0)
        body = res["body"]
        self.assertEqual(body["rc"], 0, body.get("output"))
        self.assertIn("event 1/2 acknowledged", body["output"])
        self.assertIn("event 2/2 acknowledged", body["output"])
        self.assertIn("ok: svoc-fault", self.message())
        self.assertIn("exit 0", self.driver.find_element(By.ID, "cmd-output").text)
        # svoc-plant applied both events (the onset and the clear), by its own status
        wait_for(lambda: self.plant_events_applied() >= applied0 + 2, 10, "svoc-plant counting the two events")
        time.sleep(0.5)
        # the plots: phase a's grid-emulator rms at 0.1 pu = 5 V over the 1 s of the sag (one-period rms, exact
        # for a sinusoid at 50 Hz; +-2 % covers the estimator's worst case for a lost telemetry message)
        d = self.js("return {t: window.svoc.data.t, ga: window.svoc.data.v[3], gb: window.svoc.data.v[4],"
                    " pa: window.svoc.data.p[0], pb: window.svoc.data.p[1]}")
        os.makedirs(ARTIFACTS, exist_ok=True)
        with open(os.path.join(ARTIFACTS, "AFaultInjectedFromThePageReachesThePlantAndShowsInThePlots.json"), "w") as f:
            json.dump({"t_page0": t_page0, "output": body["output"], **d}, f)
        sag = [k for k, t in enumerate(d["t"]) if t > t_page0 and d["ga"][k] is not None
               and abs(d["ga"][k] - 0.1 * V_NOM) <= 0.02 * 0.1 * V_NOM]
        self.assertGreater(len(sag), 0, "phase a at 0.1 pu never plotted")
        span = d["t"][sag[-1]] - d["t"][sag[0]]
        self.assertAlmostEqual(span, 1.0 - 0.02, delta=0.03)   # 1 s sag, less the one-period rms window
        healthy = [d["gb"][k] for k in sag]
        self.assertTrue(all(abs(v - V_NOM) <= 0.02 * V_NOM for v in healthy), "phase b left nominal")
        # and phase a's power collapsed in the plotted window (0.1 pu with the current limited)
        pa = [d["pa"][k] for k in sag[len(sag) // 2:]]
        pb = [d["pb"][k] for k in sag[len(sag) // 2:]]
        self.assertLess(max(pa), 0.5 * min(pb))
        self.driver.execute_script("window.scrollTo(0, 0)")

    def test_CommandsWithoutTheTokenOrWithABadValueAreRefusedVisibly(self):
        applied0 = wait_for(lambda: self.plant_events_applied() is not None and [self.plant_events_applied()], 10,
                            "plant status")[0]
        # out of range: svoc-fault's own limit refuses it (exit 2, nothing sent), the page says so
        self.set_value("sag-residual", "5")
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        res = self.wait_command_done(n0)
        self.assertEqual(res["body"]["rc"], 2)
        msg = self.message()
        self.assertIn("REFUSED", msg)
        self.assertIn("residual out of range: 5 pu (allowed [0, 1.2] pu", msg)
        self.assertEqual(self.driver.find_element(By.ID, "message").get_attribute("class"), "bad")
        # not a number: the console refuses it before svoc-fault, naming the field
        self.set_value("sag-residual", "0.1; --arm")
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        res = self.wait_command_done(n0)
        self.assertEqual(res["status"], 400)
        self.assertIn("refused: residual: '0.1; --arm' is not a number", self.message())
        # without the token (the cookie gone): refused, visibly
        self.set_value("sag-residual", "0.1")
        self.driver.delete_all_cookies()
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        res = self.wait_command_done(n0)
        self.assertEqual(res["status"], 401)
        self.assertIn("refused: no or wrong access token", self.message())
        # the same from outside the page: the API, the WebSocket, a wrong token, another origin
        cmd = json.dumps({"cmd": "sag", "phases": "a", "residual": 0.1, "for_s": 0.5}).encode()
        self.assertEqual(self.http("/api/command", "POST", cmd, {"Content-Type": "application/json"})[0], 401)
        self.assertEqual(self.http("/api/command", "POST", cmd, {"Authorization": "Bearer " + "x" * 48})[0], 401)
        self.assertEqual(self.http("/ws", headers={"Connection": "Upgrade", "Upgrade": "websocket",
                                                   "Sec-WebSocket-Version": "13", "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ=="})[0], 401)
        self.assertEqual(self.http("/", headers={})[0], 401)
        self.assertEqual(self.http("/api/command", "POST", cmd, {"Authorization": "Bearer " + self.token,
                                                                 "Origin": "http://evil.example"})[0], 403)
        self.assertEqual(self.http("/api/info", headers={"Authorization": "Bearer " + self.token,
                                                         "Host": "evil.example:8765"})[0], 421)
        time.sleep(1.0)
        self.assertEqual(self.plant_events_applied(), applied0, "a refused command reached the plant")
        # the page, given the token again, works
        self.driver.get(f"http://127.0.0.1:{PORT}/?token={self.token}")
        wait_for(lambda: self.js("return window.svoc && window.svoc.frames.length > 5"), 30, "the page again")

    def test_TheScrolledPlotsShowWhatAWholeRedrawOfTheSameDataShows(self):
        """The plots draw only their new columns at each update (scope.js): after a sag (steps, ringing)
        and many scrolled draws, the canvas equals a whole redraw of the same points, except for the
        pixels where the two differ by construction: the phase of the dashed grid lines, restarted at
        each strip, and the antialiasing at a strip's edges, a few pixels per series and draw."""
        self.set_value("sag-residual", "0.3")
        self.set_value("sag-for", "1.0")
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        self.assertEqual(self.wait_command_done(n0)["body"]["rc"], 0)
        time.sleep(1.0)   # ~25 more scrolled draws after the clear
        r = self.js("""const S = window.svoc, sc = S.scope, c = sc.canvas, ctx = sc.ctx;
            S.data.provisional = S.provisional;
            sc.draw(S.data);   // up to date with the points already received (one script: no frame between)
            const inc = sc.stats.incremental, a = ctx.getImageData(0, 0, c.width, c.height).data;
            sc.clear(); sc.draw(S.data);
            const b = ctx.getImageData(0, 0, c.width, c.height).data;
            let differ = 0, ink = 0;
            for (let k = 0; k < a.length; k += 4) {
              const d = Math.abs(a[k] - b[k]) + Math.abs(a[k + 1] - b[k + 1]) + Math.abs(a[k + 2] - b[k + 2]);
              if (d > 96) differ++;
              if (b[k] + b[k + 1] + b[k + 2] < 600) ink++;
            }
            return {differ: differ, ink: ink, pixels: a.length / 4, incremental: inc, held: S.data.t.length};""")
        print(f"scrolled vs whole redraw: {r['differ']} of {r['pixels']} pixels differ, {r['ink']} drawn; "
              f"{r['incremental']} scrolled draws, {r['held']} points per series", file=sys.stderr)
        self.assertGreater(r["incremental"], 25)
        self.assertGreater(r["held"], 100)   # > 1 s of points: the sag's steps scrolled through
        self.assertGreater(r["ink"], 0.02 * r["pixels"])   # lines, axes and text are there
        # the grid lines' dashes (3 series x ~800 columns at most) and strip edges: well below 0.5 %
        self.assertLess(r["differ"], 0.005 * r["pixels"])

    def test_ThePageKeepsWorkingWhenSvocRtRestarts(self):
        before = self.rendered_frames(50)
        self.assert_live_matches_telemetry(before)
        rt = self.procs["rt"]
        rt.send_signal(signal.SIGKILL)
        rt.wait()
        wait_for(lambda: "no telemetry from svoc-rt" in self.driver.find_element(By.ID, "stale").text
                 and self.driver.find_element(By.ID, "stale").is_displayed(), 10, "the page showing the telemetry stale")
        self.driver.save_screenshot(os.path.join(ARTIFACTS, "ThePageKeepsWorkingWhenSvocRtRestarts_stale.png"))
        last_sample = before[-1]["sample"]
        self.start_rt()    # within the plant's 10 s patience: the lock-step run goes on with a new controller
        wait_for(lambda: not self.driver.find_element(By.ID, "stale").is_displayed(), 30, "live telemetry again")
        time.sleep(2.0)
        after = self.rendered_frames(50)
        self.assertGreater(after[-1]["sample"], last_sample)
        self.assert_live_matches_telemetry(after)
        self.assertTrue(self.js("return window.svoc.connected"))
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-status")
        self.assertEqual(self.wait_command_done(n0)["body"]["rc"], 0)


class FakeSource(threading.Thread):
    """A programmable AC source on 127.0.0.1: answers *IDN? as a Chroma 61845 and every other query
    with 1 (*OPC?), records every line it receives."""

    def __init__(self):
        super().__init__(daemon=True)
        import socket
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.port = self.sock.getsockname()[1]
        self.lines = []
        self.connections = 0

    def run(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.connections += 1
            with conn:
                buf = b""
                while True:
                    data = conn.recv(4096)
                    if not data:
                        break
                    buf += data
                    while b"\n" in buf:
                        line, buf = buf.split(b"\n", 1)
                        text = line.decode().strip()
                        self.lines.append(text)
                        if text == "*IDN?":
                            conn.sendall(b"Chroma ATE,61845,123456,1.00\n")
                        elif text.endswith("?"):
                            conn.sendall(b"1\n")


class ConsoleRealTarget(ConsoleBench):
    """A real (SCPI) target: the page shows svoc-fault's dry run and sends only after the operator confirms."""
    HIL = False

    def setUp(self):
        self.source = FakeSource()
        self.source.start()
        super().setUp()

    def tearDown(self):
        self.source.sock.close()

    def console_args(self):
        return ["--target", "scpi-tcp", "--scpi-host", "127.0.0.1", "--scpi-port", str(self.source.port),
                "--profile", "chroma_61800"]

    def test_ARealTargetGetsNothingUntilTheOperatorConfirmsTheDryRun(self):
        self.assertIn("REAL", self.driver.find_element(By.ID, "target").text)
        self.set_value("sag-residual", "0.5")
        self.set_value("sag-for", "1.0")
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        res = self.wait_command_done(n0)["body"]
        self.assertTrue(res["needs_confirm"])
        self.assertEqual(res["rc"], 0)
        box = self.driver.find_element(By.ID, "confirm")
        self.assertTrue(box.is_displayed())
        shown = self.driver.find_element(By.ID, "confirm-text").text
        self.assertIn("dry run", shown)
        self.assertIn("LIST", shown)                 # the Chroma LIST transient that would be sent
        self.assertEqual(self.source.connections, 0)  # a dry run never connects
        self.driver.save_screenshot(os.path.join(ARTIFACTS, "ARealTargetGetsNothingUntilTheOperatorConfirmsTheDryRun_confirm.png"))
        # cancel: nothing sent
        self.click("btn-cancel")
        self.assertIn("cancelled: nothing sent", self.message())
        time.sleep(0.5)
        self.assertEqual(self.source.connections, 0)
        # over the bench limit (max_residual_pu 1.1): svoc-fault's dry run refuses it, no confirmation offered
        self.set_value("sag-residual", "1.15")
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        res = self.wait_command_done(n0)["body"]
        self.assertEqual(res["rc"], 2)
        self.assertNotIn("needs_confirm", res)
        self.assertIn("limit violation", self.message())
        self.assertFalse(self.driver.find_element(By.ID, "confirm").is_displayed())
        # a confirmation is for the command it was shown for, once
        self.set_value("sag-residual", "0.5")
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        nonce = self.wait_command_done(n0)["body"]["confirm"]
        other = json.dumps({"cmd": "sag", "phases": "abc", "residual": 0.0, "for_s": 1.0, "confirm": nonce}).encode()
        code, body = self.http("/api/command", "POST", other, {"Authorization": "Bearer " + self.token,
                                                               "Content-Type": "application/json"})
        self.assertEqual(code, 409)
        self.assertIn("confirmation was for a different command", json.loads(body)["error"])
        same = json.dumps({"cmd": "sag", "phases": "a", "residual": 0.5, "unit": "pu", "for_s": 1.0, "ramp_s": 0,
                           "confirm": nonce}).encode()
        code, body = self.http("/api/command", "POST", same, {"Authorization": "Bearer " + self.token,
                                                              "Content-Type": "application/json"})
        self.assertEqual(code, 409)
        self.assertIn("unknown or already used", json.loads(body)["error"])  # consumed by the wrong one
        self.assertEqual(self.source.connections, 0)
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-sag")
        self.wait_command_done(n0)
        n0 = self.js("return window.svoc.commands.length")
        self.click("btn-confirm")
        res = self.wait_command_done(n0)["body"]
        self.assertEqual(res["rc"], 0, res.get("output"))
        self.assertIn("--arm", res["argv"])
        self.assertEqual(self.source.lines[0], "*IDN?")
        self.assertTrue(any("LIST" in line for line in self.source.lines), self.source.lines)
        self.assertIn("ok: svoc-fault", self.message())


if __name__ == "__main__":
    unittest.main()
