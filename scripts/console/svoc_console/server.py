"""svoc-console: the operator's web console of the HIL bench (docs/CONSOLE.md).

Its own process, off the real-time path: it only listens on the ops bus (telemetry, status, acks;
never the control bus, whose 20 kHz traffic it would have to read) and runs ``svoc-fault`` for every
command. The HTTP + WebSocket server is aiohttp; the page's plots are uPlot; every asset is served
from this machine (the project's setup fetched them from PyPI and npm).

    scripts/svoc-console [--bind 127.0.0.1] [--port 8765] [--token-file FILE] [--runs DIR ...]
                         [--target virtual|scpi-tcp|scpi-serial ...]
Exit codes: 0 stopped by SIGINT / SIGTERM, 1 could not serve (port in use, LCM), 2 bad arguments.
"""

import argparse
import asyncio
import ipaddress
import json
import os
import signal
import sys
import threading
import time
import tomllib

from aiohttp import web, WSMsgType

from . import access, commands, names, runs, telemetry, udpm

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
WEB = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "web"))
CHANNELS_OPS = ("SVOC_TELEM", "SVOC_STATUS_RT", "SVOC_STATUS_PLANT", "SVOC_SETPOINT_ACK", "SVOC_RESET_ACK")
COMMAND_TIMEOUT_S = 600.0
CLIENT_QUEUE = 50   # frames (2 s at 25 Hz) a slow page may lag before it is disconnected and re-synced
# The LCM thread takes what arrived, then sleeps this long before it looks again: 1 kHz of telemetry is
# read in batches of ~5 instead of one wake-up per message. Every wake-up is an IPI sent from the
# sender's CPU (svoc-rt's: the kernel delivers multicast in the sender's context) to the console's;
# 5 ms is an eighth of an update period (the pages get the newest sample at most 5 ms later).
RX_BATCH_S = 0.005


def log(msg):
    print(f"svoc-console: {msg}", file=sys.stderr, flush=True)


# ---- LCM (its own thread; LCM's Python handle is blocking) ------------------------------------------
def _to_dict(msg):
    out = {}
    for k in msg.__slots__:
        v = getattr(msg, k)
        if isinstance(v, (bytes, bytearray)):
            continue  # auth_mac: not for the page
        # arrays decode as lists, boolean arrays as a one-shot map (lcm-gen --python): make them lists
        out[k] = v if isinstance(v, (int, float, str)) else list(v)
    return out


class LcmListener(threading.Thread):
    """The ops bus through the console's own filtered receive path (udpm.py: the full-rate telemetry's
    fragments are dropped in the kernel), decoded with the lcm-gen Python types."""

    def __init__(self, url, types_dir, view, lock):
        super().__init__(name="lcm", daemon=True)
        sys.path.insert(0, types_dir)
        from svoc_lcm import telemetry_t, status_t, setpoint_ack_t, reset_ack_t  # noqa: E402 (lcm-gen --python)
        self.types = {"SVOC_TELEM": telemetry_t, "SVOC_STATUS_RT": status_t, "SVOC_STATUS_PLANT": status_t,
                      "SVOC_SETPOINT_ACK": setpoint_ack_t, "SVOC_RESET_ACK": reset_ack_t}
        self.rx = udpm.Receiver(url)
        self.view, self.lock = view, lock
        self.stop = threading.Event()
        self.decode_errors = 0

    def _on_message(self, channel, data):
        try:
            m = _to_dict(self.types[channel].decode(data))
        except (ValueError, KeyError, IndexError, OSError):
            self.decode_errors += 1
            return
        now = time.time()
        with self.lock:
            if channel == "SVOC_TELEM":
                self.view.add_telemetry(m, now)
            elif channel == "SVOC_STATUS_RT":
                self.view.add_status("svoc-rt", m, now)
            elif channel == "SVOC_STATUS_PLANT":
                self.view.add_status("svoc-plant", m, now)
            else:
                self.view.add_ack("setpoint" if channel == "SVOC_SETPOINT_ACK" else "reset", m, now)

    def run(self):
        while not self.stop.is_set():
            batch = self.rx.poll(0.1, max_messages=1024)
            for channel, data in batch:
                if channel in self.types:
                    self._on_message(channel, data)
            if batch:
                time.sleep(RX_BATCH_S)


# ---- svoc-fault as a child process -------------------------------------------------------------------
class FaultRunner:
    """Runs svoc-fault (never through a shell), one command at a time (clear and status may run beside
    another), streaming its output to every page."""

    def __init__(self, fault_bin, target_opts, real_target, presets, broadcast):
        self.fault_bin = fault_bin
        self.target_opts = target_opts
        self.real_target = real_target
        self.presets = presets
        self.broadcast = broadcast
        self.running = {}   # id -> process
        self.next_id = 1
        self.confirm = commands.Confirmations(time.monotonic)

    async def execute(self, argv, mode):
        """mode: 'send' (virtual), 'dry-run' or 'arm'. Returns {id, argv, rc, output}."""
        cid = self.next_id
        self.next_id += 1
        extra = {"dry-run": ["--dry-run"], "arm": ["--arm"]}.get(mode, [])
        full = [self.fault_bin, *self.target_opts, *extra, *argv]
        shown = " ".join(["svoc-fault", *self.target_opts, *extra, *argv])
        await self.broadcast({"kind": "command-start", "id": cid, "argv": shown, "mode": mode})
        proc = await asyncio.create_subprocess_exec(*full, stdin=asyncio.subprocess.DEVNULL,
                                                    stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT)
        self.running[cid] = (proc, argv[0])
        lines = []
        try:
            async def pump():
                while True:
                    line = await proc.stdout.readline()
                    if not line:
                        break
                    text = line.decode("utf-8", "replace").rstrip("\n")
                    lines.append(text)
                    await self.broadcast({"kind": "command-output", "id": cid, "line": text})
                return await proc.wait()
            try:
                rc = await asyncio.wait_for(pump(), COMMAND_TIMEOUT_S)
            except asyncio.TimeoutError:
                proc.send_signal(signal.SIGINT)   # svoc-fault restores nominal on SIGINT
                rc = await proc.wait()
                lines.append(f"svoc-console: stopped after {COMMAND_TIMEOUT_S:.0f} s (SIGINT)")
        finally:
            self.running.pop(cid, None)
        result = {"id": cid, "argv": shown, "rc": rc, "ok": rc == 0, "output": "\n".join(lines), "mode": mode}
        await self.broadcast({"kind": "command-done", **result})
        return result

    def busy(self, kind):
        if kind in ("clear", "status"):
            return None
        for cid, (_, k) in self.running.items():
            if k not in ("clear", "status"):
                return f"command {cid} ({k}) is still running: wait for it, or Stop it"
        return None

    def stop_all(self):
        n = 0
        for proc, _ in self.running.values():
            if proc.returncode is None:
                proc.send_signal(signal.SIGINT)
                n += 1
        return n


# ---- the web application -----------------------------------------------------------------------------
class Console:
    def __init__(self, args, token, view, lock, runner, info):
        self.args, self.token, self.view, self.lock, self.runner, self.info = args, token, view, lock, runner, info
        self.clients = {}   # ws -> asyncio.Queue
        self.allowed_hosts = set()
        self.runs_cache = (0.0, [])
        self.frames_sent = 0
        self.clients_dropped = 0

    # access control for every request
    @web.middleware
    async def guard(self, request, handler):
        host = request.headers.get("Host", "")
        if not access.host_ok(host, self.allowed_hosts):
            return web.Response(status=421, text=f"svoc-console: Host {host!r} is not this console's address\n")
        given = access.request_token(request.headers, request.cookies, request.query)
        if not access.token_ok(self.token, given):
            msg = ("refused: no or wrong access token. Open the URL svoc-console printed at start "
                   "(http://HOST:PORT/?token=...) or send 'Authorization: Bearer TOKEN'")
            if request.path.startswith("/api") or request.path == "/ws":
                return web.json_response({"ok": False, "refused": True, "error": msg}, status=401)
            return web.Response(status=401, content_type="text/html",
                                text=f"<!doctype html><title>svoc-console</title><p id='refused'>{msg}</p>")
        if request.method != "GET" or request.path == "/ws":
            if not access.origin_ok(request.headers.get("Origin"), host):
                return web.json_response({"ok": False, "refused": True,
                                          "error": "refused: request from another origin"}, status=403)
        if "token" in request.query and request.method == "GET" and request.path == "/":
            resp = web.Response(status=302, headers={"Location": "/"})
            resp.set_cookie(access.COOKIE, self.token, httponly=True, samesite="Strict", path="/")
            return resp
        resp = await handler(request)
        resp.headers["Cache-Control"] = "no-store"
        resp.headers["Content-Security-Policy"] = ("default-src 'self'; img-src 'self' data:; "
                                                   "style-src 'self' 'unsafe-inline'; connect-src 'self'")
        return resp

    async def index(self, request):
        return web.FileResponse(os.path.join(WEB, "index.html"))

    async def asset(self, request):
        name = request.match_info["name"]
        path = self.info["assets"].get(name)
        if path is None:
            raise web.HTTPNotFound()
        return web.FileResponse(path)

    async def api_info(self, request):
        return web.json_response({k: v for k, v in self.info.items() if k != "assets"})

    async def api_command(self, request):
        try:
            cmd = await request.json()
        except (ValueError, UnicodeDecodeError):
            return web.json_response({"ok": False, "error": "command: not JSON"}, status=400)
        try:
            argv = commands.build_argv(cmd, self.runner.presets)
        except commands.CommandError as e:
            return web.json_response({"ok": False, "error": f"refused: {e}"}, status=400)
        busy = self.runner.busy(argv[0])
        if busy:
            return web.json_response({"ok": False, "error": f"refused: {busy}"}, status=409)
        if self.runner.real_target and argv[0] not in ("status",):
            nonce = cmd.get("confirm") if isinstance(cmd, dict) else None
            if not nonce:
                dry = await self.runner.execute(argv, "dry-run")
                if dry["rc"] != 0:
                    return web.json_response({**dry, "error": "refused by svoc-fault (dry run)"})
                return web.json_response({**dry, "ok": False, "needs_confirm": True,
                                          "confirm": self.runner.confirm.issue(argv)})
            ok, why = self.runner.confirm.redeem(nonce, argv)
            if not ok:
                return web.json_response({"ok": False, "error": f"refused: {why}"}, status=409)
            return web.json_response(await self.runner.execute(argv, "arm"))
        if self.runner.real_target and argv[0] == "status":
            return web.json_response(await self.runner.execute(argv, "arm"))
        return web.json_response(await self.runner.execute(argv, "send"))

    async def api_stop(self, request):
        n = self.runner.stop_all()
        return web.json_response({"ok": True, "stopped": n})

    def _runs(self):
        t, cached = self.runs_cache
        if time.monotonic() - t > 5.0:
            cached = runs.scan(self.args.runs)
            self.runs_cache = (time.monotonic(), cached)
        return cached

    async def api_runs(self, request):
        listed = await asyncio.get_running_loop().run_in_executor(None, self._runs)
        return web.json_response([{k: v for k, v in r.items() if k not in ("path", "root")} for r in listed])

    async def api_run_file(self, request):
        path = runs.resolve_file(self._runs(), request.query.get("id", ""), request.query.get("name", ""))
        if path is None:
            raise web.HTTPNotFound(text="no such run file")
        return web.FileResponse(path)

    async def ws(self, request):
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)
        q = asyncio.Queue(maxsize=CLIENT_QUEUE)
        with self.lock:
            hist = self.view.history(time.time())
        await ws.send_str(json.dumps({**hist, "info": {k: v for k, v in self.info.items() if k != "assets"}}))
        self.clients[ws] = q
        sender = asyncio.create_task(self._send_loop(ws, q))
        try:
            async for msg in ws:
                if msg.type == WSMsgType.ERROR:
                    break
        finally:
            sender.cancel()
            self.clients.pop(ws, None)
        return ws

    async def _send_loop(self, ws, q):
        while True:
            text = await q.get()
            await ws.send_str(text)

    def _queue(self, text):
        for ws, q in list(self.clients.items()):
            try:
                q.put_nowait(text)
            except asyncio.QueueFull:   # a stalled page: drop it; it reconnects and gets the history
                self.clients.pop(ws, None)
                self.clients_dropped += 1
                asyncio.ensure_future(ws.close(message=b"too slow"))

    async def broadcast(self, event):
        self._queue(json.dumps({"type": "event", "event": event}))

    async def ticker(self):
        period = 1.0 / self.args.update_hz
        nxt = time.monotonic()
        while True:
            nxt += period
            await asyncio.sleep(max(0.0, nxt - time.monotonic()))
            if nxt < time.monotonic() - 1.0:
                nxt = time.monotonic()   # fell behind (suspended): do not burst
            with self.lock:
                f = self.view.frame(time.time())
            f["clients"] = len(self.clients)
            f["server_ms"] = time.time() * 1000.0
            self._queue(json.dumps(f, allow_nan=False, default=str))
            self.frames_sent += 1


# ---- command line ------------------------------------------------------------------------------------
def parse_args(argv):
    p = argparse.ArgumentParser(prog="svoc-console", description=__doc__.split("\n\n")[0])
    p.add_argument("--bind", default="127.0.0.1", help="listen address (default 127.0.0.1: this host only)")
    p.add_argument("--port", type=int, default=8765, help="TCP port, 1..65535 (default 8765)")
    p.add_argument("--allow-remote", action="store_true",
                   help="allow --bind on an address other than loopback (the token then crosses the network in clear)")
    p.add_argument("--token-file", help="read the access token from FILE (mode 0600) instead of generating one")
    p.add_argument("--config", default=os.path.join(REPO, "config", "svoc.toml"), help="parameter table ([hil] ops_url, [plant])")
    p.add_argument("--ops-url", help="ops bus LCM URL (default: [hil] ops_url of --config)")
    p.add_argument("--types", default=os.path.join(REPO, "build", "lcm_types", "python"),
                   help="lcm-gen'erated Python types (the build's lcm_types/python)")
    p.add_argument("--fault-bin", default=os.path.join(REPO, "build", "rt_app", "app", "svoc-fault"), help="svoc-fault executable")
    p.add_argument("--sim-bin", default=os.path.join(REPO, "build", "rt_app", "app", "svoc-sim"),
                   help="svoc-sim executable (its --list-names is the table of trip-cause names)")
    p.add_argument("--assets", default=os.path.join(REPO, "build", "console_web", "node_modules", "uplot", "dist"),
                   help="uPlot's dist folder (scripts/console_assets.sh)")
    p.add_argument("--runs", action="append", help="folder with past runs (repeatable; default out/)")
    p.add_argument("--update-hz", type=float, default=25.0, help="page updates per second, 20..60 (default 25)")
    p.add_argument("--window-s", type=float, default=10.0, help="plot window, s of simulated time, 1..120 (default 10)")
    g = p.add_argument_group("svoc-fault target (passed to every svoc-fault command)")
    g.add_argument("--target", default="virtual", choices=("virtual", "scpi-tcp", "scpi-serial"))
    g.add_argument("--scpi-host", help="svoc-fault --host")
    g.add_argument("--scpi-port", type=int, help="svoc-fault --port")
    g.add_argument("--device", help="svoc-fault --device (scpi-serial)")
    g.add_argument("--baud", type=int, help="svoc-fault --baud")
    g.add_argument("--profile", help="svoc-fault --profile")
    g.add_argument("--bench", help="svoc-fault --bench (limits)")
    g.add_argument("--key-file", help="svoc-fault --key-file (the console never reads it)")
    g.add_argument("--timeout", help="svoc-fault --timeout, e.g. 2s")
    a = p.parse_args(argv)
    problems = []
    if not 1 <= a.port <= 65535:
        problems.append(f"--port {a.port}: allowed 1..65535")
    if not 20.0 <= a.update_hz <= 60.0:
        problems.append(f"--update-hz {a.update_hz}: allowed 20..60")
    if not 1.0 <= a.window_s <= 120.0:
        problems.append(f"--window-s {a.window_s}: allowed 1..120")
    try:
        if not ipaddress.ip_address(a.bind).is_loopback and not a.allow_remote:
            problems.append(f"--bind {a.bind}: not a loopback address; add --allow-remote to serve other hosts")
    except ValueError:
        problems.append(f"--bind {a.bind!r}: not an IP address")
    for opt, prog in (("fault_bin", "svoc-fault"), ("sim_bin", "svoc-sim")):
        if not os.access(getattr(a, opt), os.X_OK):
            problems.append(f"--{opt.replace('_', '-')} {getattr(a, opt)}: not an executable (build {prog} first)")
    if not os.path.isfile(os.path.join(a.types, "svoc_lcm", "telemetry_t.py")):
        problems.append(f"--types {a.types}: no svoc_lcm/telemetry_t.py (build the target svoc_lcm_types_py)")
    if not os.path.isfile(os.path.join(a.assets, "uPlot.iife.min.js")):
        problems.append(f"--assets {a.assets}: no uPlot.iife.min.js (run scripts/console_assets.sh)")
    if not problems:
        try:
            telemetry.use_names(names.load(a.sim_bin))
        except (names.NamesError, ValueError) as e:
            problems.append(f"--sim-bin: {e}")
    if problems:
        for m in problems:
            print(f"svoc-console: {m}", file=sys.stderr)
        sys.exit(2)
    a.runs = a.runs or [os.path.join(REPO, "out")]
    return a


def target_options(a):
    opts = [f"--config={a.config}"]
    if a.target != "virtual":
        opts.append(f"--target={a.target}")
    for name, opt in (("scpi_host", "--host"), ("scpi_port", "--port"), ("device", "--device"), ("baud", "--baud"),
                      ("profile", "--profile"), ("bench", "--bench"), ("key_file", "--key-file"), ("timeout", "--timeout")):
        v = getattr(a, name)
        if v is not None:
            opts.append(f"{opt}={v}")
    return opts


def load_config(path):
    try:
        with open(path, "rb") as f:
            cfg = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        print(f"svoc-console: --config {path}: {e}", file=sys.stderr)
        sys.exit(2)
    hil, plant = cfg.get("hil", {}), cfg.get("plant", {})
    return (hil.get("ops_url", "udpm://239.255.76.67:7668?ttl=0"), float(plant.get("grid_hz", 50.0)),
            float(plant.get("grid_v_rms", 50.0)))


async def serve(a, token):
    ops_url, f_nom, v_nom = load_config(a.config)
    ops_url = a.ops_url or ops_url
    if ops_url.startswith("udpm://") and "recv_buf_size" not in ops_url:
        # 1 kHz telemetry into a Python thread: a 16 MiB socket buffer rides out a few 100 ms of starvation
        ops_url += ("&" if "?" in ops_url else "?") + "recv_buf_size=16777216"
    if "ttl=0" not in ops_url and not a.ops_url:
        log(f"WARNING: ops bus {ops_url} may cross the LAN")
    lock = threading.Lock()
    view = telemetry.ConsoleView(f_nom_hz=f_nom, v_nom_rms=v_nom, window_s=a.window_s)
    opts = target_options(a)
    lst = await asyncio.create_subprocess_exec(a.fault_bin, *opts, "list", stdout=asyncio.subprocess.PIPE,
                                               stderr=asyncio.subprocess.STDOUT, stdin=asyncio.subprocess.DEVNULL)
    out, _ = await lst.communicate()
    presets = commands.parse_presets(out.decode("utf-8", "replace")) if lst.returncode == 0 else []
    if lst.returncode != 0:
        log(f"svoc-fault list failed (exit {lst.returncode}): {out.decode('utf-8', 'replace').strip()}")
    real = a.target in commands.REAL_TARGETS
    assets = {"uPlot.iife.min.js": os.path.join(a.assets, "uPlot.iife.min.js"),
              "uPlot.min.css": os.path.join(a.assets, "uPlot.min.css")}
    for n in ("console.js", "scope.js", "console.css"):
        assets[n] = os.path.join(WEB, n)
    info = {"target": a.target, "real_target": real, "target_options": " ".join(opts), "presets": presets,
            "update_hz": a.update_hz, "window_s": a.window_s, "ops_url": ops_url, "f_nom_hz": f_nom,
            "v_nom_rms": v_nom, "assets": assets}
    console = Console(a, token, view, lock, None, info)
    console.runner = FaultRunner(a.fault_bin, opts, real, presets, console.broadcast)
    try:
        listener = LcmListener(ops_url, a.types, view, lock)
    except (OSError, RuntimeError, ValueError) as e:
        log(f"cannot open the ops bus {ops_url}: {e}")
        return 1
    listener.start()
    app = web.Application(middlewares=[console.guard], client_max_size=64 * 1024)
    app.add_routes([web.get("/", console.index), web.get("/static/{name}", console.asset),
                    web.get("/ws", console.ws), web.get("/api/info", console.api_info),
                    web.post("/api/command", console.api_command), web.post("/api/stop", console.api_stop),
                    web.get("/api/runs", console.api_runs), web.get("/api/runs/file", console.api_run_file)])
    runner = web.AppRunner(app, access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, a.bind, a.port)
    try:
        await site.start()
    except OSError as e:
        log(f"cannot listen on {a.bind}:{a.port}: {e.strerror}")
        return 1
    host = f"[{a.bind}]" if ":" in a.bind else a.bind
    console.allowed_hosts = {f"{host}:{a.port}", f"localhost:{a.port}"}
    url = f"http://{host}:{a.port}/"
    if a.token_file:
        print(f"svoc-console: serving {url} (token from {a.token_file}: open {url}?token=...)", flush=True)
    else:
        print(f"svoc-console: open {url}?token={token}", flush=True)
    log(f"ops bus {ops_url}; target {a.target}; {len(presets)} presets; pages updated {a.update_hz:g}/s")
    tick = asyncio.create_task(console.ticker())
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    await stop.wait()
    console.runner.stop_all()
    tick.cancel()
    listener.stop.set()
    await runner.cleanup()
    log(f"stopped: {console.frames_sent} frames sent, {view.telemetry_count} telemetry messages, "
        f"{listener.decode_errors} undecodable, {console.clients_dropped} slow pages dropped")
    return 0


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        token = access.load_token_file(a.token_file) if a.token_file else access.new_token()
    except access.AccessError as e:
        print(f"svoc-console: {e}", file=sys.stderr)
        return 2
    return asyncio.run(serve(a, token))


if __name__ == "__main__":
    sys.exit(main())
