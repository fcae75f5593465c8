// svoc-console page: live view of the ops bus (WebSocket frames from svoc-console) and the commands,
// which the server runs through svoc-fault. No third-party requests: every asset is served by the console.
// An ES module (index.html loads it with type="module"): its top level is its own scope, strict.
import { Scope } from "/static/scope.js";

const PH = ["a", "b", "c"];
const COLORS = ["#d62728", "#2ca02c", "#1f77b4"];
const S = window.svoc = { frames: [], session: null, data: {}, plots: {}, info: null, messages: [],
                          commands: [], connected: false, frameCount: 0, drawMs: [] };
const $ = (id) => document.getElementById(id);
let windowS = 10, ws = null, retryMs = 500, pendingConfirm = null;

function fmt(v, d) { return (v === null || v === undefined || !isFinite(v)) ? "-" : Number(v).toFixed(d); }

// The DOM is written only where a shown text or class changes: a write invalidates style and layout
// (and a repaint of the damaged area), which is most of a draw's cost when four pages share a core.
const shown = new Map();   // element -> [text, class] last written
function put(el, text, cls) {   // text null: the class only
  let old = shown.get(el);
  if (old === undefined) { old = [text === null ? null : el.textContent, el.className]; shown.set(el, old); }
  if (text !== null && old[0] !== text) { el.textContent = text; old[0] = text; }
  if (cls !== undefined && old[1] !== cls) { el.className = cls; old[1] = cls; }
}
const byId = new Map();
function $c(id) { let el = byId.get(id); if (!el) { el = $(id); byId.set(id, el); } return el; }

function message(text, bad) {
  const m = $("message");
  m.textContent = text;
  m.className = bad ? "bad" : "good";
  S.messages.push({ text: text, bad: !!bad, ms: Date.now() });
}

// ---- plots ---------------------------------------------------------------------------------------
const PLOTS = {
  p: { title: "P per phase (W)", series: [["p", 0, "P a"], ["p", 1, "P b"], ["p", 2, "P c"]] },
  q: { title: "Q per phase (var)", series: [["q", 0, "Q a"], ["q", 1, "Q b"], ["q", 2, "Q c"]] },
  i: { title: "I rms per phase (A)", series: [["i", 0, "I a"], ["i", 1, "I b"], ["i", 2, "I c"]] },
  v: { title: "V rms: PCC (solid), grid (dashed) (V)",
       series: [["vpcc", 0, "PCC a"], ["vpcc", 1, "PCC b"], ["vpcc", 2, "PCC c"],
                ["vgrid", 0, "grid a", 1], ["vgrid", 1, "grid b", 1], ["vgrid", 2, "grid c", 1]] },
  f: { title: "frequency (Hz)", series: [["fosc", null, "oscillator"], ["fgrid", null, "grid"]] },
};

function emptyData() {
  S.provisional = false;
  if (S.scope) S.scope.clear();
  const d = { t: [] };
  for (const k in PLOTS) d[k] = PLOTS[k].series.map(() => []);
  return d;
}

// One canvas for all plots, scrolled by whole pixel columns at each draw (scope.js): only the new
// points are drawn, not the 17 000 of the window
function makePlots() {
  const width = Math.max(400, Math.min(900, window.innerWidth - 520));
  const plots = Object.keys(PLOTS).map((k) => ({
    key: k, title: PLOTS[k].title,
    // frequency: at least 0.2 Hz shown, so a steady 50 Hz is a line, not noise blown up
    minSpan: k === "f" ? 0.2 : 0,
    series: PLOTS[k].series.map((s, j) => ({ label: s[2], color: k === "f" ? ["#9467bd", "#ff7f0e"][j] : COLORS[s[1] % 3],
                                             dash: s[3] ? [6, 4] : null })) }));
  S.scope = new Scope($("plots-canvas"), plots, windowS);
  S.scope.resize(width, 170);
}

// The server's points are one per 10 ms bucket; the last one of a message may be the bucket still
// filling ("provisional"): it is replaced by the next points that arrive. Points not newer than the
// last one held (a frame overlapping the history the page started from) are skipped.
function appendPoints(pts) {
  const d = S.data;
  const n = pts.t.length;
  if (!n) return;
  if (S.provisional && d.t.length) {
    d.t.pop();
    for (const k in PLOTS) d[k].forEach((a) => a.pop());
  }
  S.provisional = !!pts.provisional;
  for (let j = 0; j < n; j++) {
    if (d.t.length && pts.t[j] <= d.t[d.t.length - 1]) continue;
    d.t.push(pts.t[j]);
    for (const k in PLOTS) {
      PLOTS[k].series.forEach((s, m) => {
        const col = pts[s[0]][j];
        d[k][m].push(s[1] === null ? col : (col ? col[s[1]] : null));
      });
    }
  }
  // the scrolling window: drop what is older than window_s before the newest point
  if (d.t.length) {
    const tmin = d.t[d.t.length - 1] - windowS;
    let cut = 0;
    while (cut < d.t.length && d.t[cut] < tmin) cut++;
    if (cut) {
      d.t.splice(0, cut);
      for (const k in PLOTS) d[k].forEach((a) => a.splice(0, cut));
    }
  }
}

function redraw() {
  S.data.provisional = S.provisional;
  S.scope.draw(S.data);
}

// ---- live values and status ----------------------------------------------------------------------
function showLive(L) {
  put($c("live-sample"), String(L.sample));
  put($c("live-t"), fmt(L.t_s, 3));
  PH.forEach((p, k) => {
    put($c("live-p-" + p), fmt(L.p[k], 1));
    put($c("live-q-" + p), fmt(L.q[k], 1));
    put($c("live-i-" + p), fmt(L.i[k], 3));
    put($c("live-vpcc-" + p), fmt(L.vpcc[k], 2));
    put($c("live-vgrid-" + p), fmt(L.vgrid[k], 2));
    put($c("live-sp-" + p), fmt(L.p_target[k], 0) + " / " + fmt(L.q_target[k], 0));
    put($c("live-lim-" + p), L.limiting[k] ? "LIMITING" : "-", L.limiting[k] ? "warn" : "");
    put($c("live-flt-" + p), L.faulty[k] ? "FAULTY" : "-", L.faulty[k] ? "warn" : "");
  });
  put($c("live-fosc"), fmt(L.fosc, 3));
  put($c("live-fgrid"), fmt(L.fgrid, 3));
  put($c("live-vdc"), fmt(L.v_dc, 1));
  put($c("live-mode"), L.mode_name, L.mode === 2 ? "bad" : (L.mode === 1 ? "good" : "warn"));
  put($c("live-est"), L.estimator_name);
  put($c("live-gates"), L.gates ? "on" : "OFF");
  put($c("stale"), "no telemetry from svoc-rt for " + fmt(L.age_s, 1) + " s", L.stale ? "bad" : "hidden");
}

const STATUS_ROWS = [
  ["state_name", "state"], ["stop_cause_name", "run ended because"], ["sample", "sample"],
  ["degraded_names", "degraded"], ["age_s", "heartbeat age (s)"], ["sessions", "sessions"],
  ["rx", "rx"], ["tx", "tx"], ["rx_dropped", "rx dropped"], ["tx_dropped", "tx dropped"],
  ["decode_errors", "decode errors"], ["counter_gaps", "counter gaps"], ["duplicates", "duplicates"],
  ["stalls", "lock-step stalls"], ["meas_timeouts", "measurement timeouts"], ["meas_rejected", "measurements rejected"],
  ["commands_rejected", "commands rejected"], ["telemetry_dropped", "telemetry dropped"],
  ["setpoints_accepted", "setpoints accepted"], ["setpoints_rejected", "setpoints rejected"],
  ["grid_events_applied", "grid events applied"], ["grid_events_rejected", "grid events rejected"],
  ["auth_rejected_unauthenticated", "auth: unauthenticated"], ["auth_rejected_bad_mac", "auth: bad MAC"],
  ["auth_rejected_replayed", "auth: replayed"], ["auth_rejected_stale", "auth: stale"],
  ["lcm_fragments_dropped", "LCM fragments dropped"], ["overruns", "overruns"],
  ["latency_p99_ns", "wake latency p99 (ns)"], ["compute_p99_ns", "compute p99 (ns)"],
  ["rss_kb", "RSS (KiB)"], ["log_dropped", "log dropped"], ["resets", "operator resets"],
];

let statusCells = null;   // per row: [tr, td svoc-rt, td svoc-plant], built once

function showStatus(st) {
  if (!statusCells) {
    const tb = document.querySelector("#status-table tbody");
    tb.innerHTML = STATUS_ROWS.map(([key, label]) => `<tr data-key="${key}"><th>${label}</th><td>-</td><td>-</td></tr>`).join("");
    statusCells = Array.from(tb.rows, (tr) => [tr, tr.cells[1], tr.cells[2]]);
  }
  const rt = st["svoc-rt"] || {}, pl = st["svoc-plant"] || {};
  const cell = (d, key) => {
    const v = d[key];
    if (v === undefined) return "-";
    if (Array.isArray(v)) return v.length ? v.join(", ") : "none";
    if (key === "age_s") return fmt(v, 1);
    return String(v);
  };
  STATUS_ROWS.forEach(([key], r) => {
    const a = cell(rt, key), b = cell(pl, key);
    const hot = /rejected|dropped|errors|gaps|stalls|timeouts|auth|overruns/.test(key) && (a !== "0" && a !== "-" || b !== "0" && b !== "-");
    const [tr, ta, tb] = statusCells[r];
    put(ta, a);
    put(tb, b);
    put(tr, null, hot ? "warn" : "");
  });
  const trip = $c("trip");
  if (rt.trip_cause) {
    const ph = rt.trip_phase >= 0 && rt.trip_phase < 3 ? " phase " + PH[rt.trip_phase] : "";
    put(trip, `TRIPPED: ${rt.trip_name}${ph}: ${fmt(rt.trip_value, 3)} ${rt.trip_unit} (limit ${fmt(rt.trip_limit, 3)} ${rt.trip_unit}) at sample ${rt.trip_sample}`, "bad");
  } else {
    put(trip, null, "hidden");
  }
}

function addEvent(text, cls) {
  const li = document.createElement("li");
  li.textContent = new Date().toLocaleTimeString() + "  " + text;
  if (cls) li.className = cls;
  const ol = $("events");
  ol.insertBefore(li, ol.firstChild);
  while (ol.children.length > 100) ol.removeChild(ol.lastChild);
}

// ---- WebSocket -----------------------------------------------------------------------------------
function onHistory(h) {
  S.session = h.session;
  windowS = h.window_s;
  S.scope.setWindow(windowS);
  S.info = h.info;
  $("target").textContent = h.info.target + (h.info.real_target ? " (REAL: confirmation needed)" : "");
  $("session").textContent = h.session;
  const sel = $("run-preset");
  if (!sel.options.length) h.info.presets.forEach((p) => { const o = document.createElement("option"); o.textContent = p; sel.appendChild(o); });
  S.data = emptyData();
  appendPoints(h.points);
  redraw();
  (h.events || []).forEach((e) => addEvent(e.text, e.kind === "trip" ? "bad" : ""));
  if (h.status) showStatus(h.status);
}

// Frames are taken in as they come (cheap: append the points); the page is drawn at most once per
// animation frame with the newest one, so a busy browser draws less often instead of queueing frames.
let latest = null, drawPending = false, lastTextMs = -Infinity;
// The live numbers and the status table are written at most 10 times/s, the plots at every update
// (25/s): a reader takes in a changing number no faster (a digit that changes 25 times/s is a blur),
// and the text writes with their style, layout, raster and compositing were ~3 ms of a ~10 ms page
// draw, most of what is left once the plots draw only their new columns. Each text update shows the
// newest sample at that moment (window.svoc.frames lists those, so the tests compare what is shown).
const TEXT_MS = 100;

function onFrame(f) {
  if (f.reset || f.session !== S.session) {
    S.session = f.session;
    $("session").textContent = f.session;
    S.data = emptyData();
  }
  appendPoints(f.points);
  f.events.forEach((e) => addEvent(e.text, e.kind === "trip" || (e.kind === "ack" && !e.accepted) ? "bad" : ""));
  latest = f;
  S.framesReceived = (S.framesReceived || 0) + 1;
  if (!drawPending) {
    drawPending = true;
    requestAnimationFrame(draw);
  }
}

function draw() {
  drawPending = false;
  const f = latest;
  const t0 = performance.now();
  redraw();
  // the numbers at most every TEXT_MS, the plots at every draw: see TEXT_MS
  const text = t0 - lastTextMs >= TEXT_MS;
  if (text) {
    lastTextMs = t0;
    if (f.live) showLive(f.live);
    showStatus(f.status);
    put($c("tlost"), String(f.telemetry_lost));
  }
  S.frameCount++;
  // the draw's own time, uPlot's drawing included (it draws in a microtask queued by setData, before
  // this one): the script side of a draw; style, layout, paint and compositing come after it
  queueMicrotask(() => {
    S.drawMs.push(performance.now() - t0);
    if (S.drawMs.length > 250) S.drawMs.splice(0, S.drawMs.length - 250);
  });
  if (text && f.live) {   // the frames whose values are on screen
    S.frames.push({ sample: f.live.sample, utime: f.live.utime, render_ms: Date.now(), server_ms: f.server_ms, live: f.live });
    if (S.frames.length > 600) S.frames.splice(0, S.frames.length - 600);
  }
}

function onEvent(e) {
  if (e.kind === "command-start") addEvent("command " + e.id + ": " + e.argv);
  else if (e.kind === "command-done") addEvent("command " + e.id + " exit " + e.rc, e.rc ? "bad" : "good");
}

function connect() {
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  ws = new WebSocket(proto + "//" + location.host + "/ws");
  ws.onopen = () => { S.connected = true; retryMs = 500; $("conn").textContent = "connected"; $("conn").className = "good"; };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "history") onHistory(m);
    else if (m.type === "frame") onFrame(m);
    else if (m.type === "event") onEvent(m.event);
  };
  ws.onclose = (ev) => {
    S.connected = false;
    $("conn").textContent = "disconnected (" + (ev.reason || ev.code) + "), retrying";
    $("conn").className = "bad";
    setTimeout(connect, retryMs);
    retryMs = Math.min(retryMs * 2, 5000);
  };
}

// ---- commands ------------------------------------------------------------------------------------
function num(id) {
  const t = $(id).value.trim();
  if (t === "") return null;
  const v = Number(t);
  return isFinite(v) ? v : t;   // a non-number goes to the server as text and is refused there, by name
}

async function send(cmd) {
  $("cmd-output").textContent = "running: " + JSON.stringify(cmd);
  let r, body;
  try {
    r = await fetch("/api/command", { method: "POST", headers: { "Content-Type": "application/json" },
                                       body: JSON.stringify(cmd), credentials: "same-origin" });
    body = await r.json();
  } catch (err) {
    message("command not sent: " + err, true);
    return null;
  }
  S.commands.push({ cmd: cmd, status: r.status, body: body });
  if (body.needs_confirm) {
    pendingConfirm = { cmd: cmd, nonce: body.confirm };
    $("confirm-text").textContent = body.output;
    $("confirm").className = "";
    message("real target: check the dry run below and confirm", false);
    return body;
  }
  if (body.error && body.rc === undefined) {
    message(body.error, true);
    $("cmd-output").textContent = body.error;
    return body;
  }
  $("cmd-output").textContent = "$ " + body.argv + "\n" + body.output + "\nexit " + body.rc;
  if (body.rc === 0) message("ok: " + body.argv, false);
  else message("REFUSED / FAILED (svoc-fault exit " + body.rc + "): " + lastLine(body.output), true);
  return body;
}

function lastLine(t) {
  const lines = (t || "").trim().split("\n");
  return lines[lines.length - 1];
}

function wire() {
  $("f-sag").addEventListener("submit", (e) => { e.preventDefault();
    send({ cmd: "sag", phases: $("sag-phases").value, residual: num("sag-residual"), unit: $("sag-unit").value,
           for_s: num("sag-for"), ramp_s: num("sag-ramp") }); });
  $("f-clear").addEventListener("submit", (e) => { e.preventDefault(); send({ cmd: "clear", phases: $("clear-phases").value }); });
  $("f-run").addEventListener("submit", (e) => { e.preventDefault(); send({ cmd: "run", preset: $("run-preset").value }); });
  $("f-setpoint").addEventListener("submit", (e) => { e.preventDefault(); send({ cmd: "setpoint", p_w: num("sp-p"), q_var: num("sp-q") }); });
  $("btn-reset").addEventListener("click", () => send({ cmd: "reset" }));
  $("btn-status").addEventListener("click", () => send({ cmd: "status" }));
  $("btn-stop").addEventListener("click", async () => {
    const r = await fetch("/api/stop", { method: "POST", credentials: "same-origin" });
    const b = await r.json();
    message(b.ok ? "stopped " + b.stopped + " command(s)" : b.error, !b.ok);
  });
  $("btn-confirm").addEventListener("click", () => {
    if (!pendingConfirm) return;
    const c = Object.assign({}, pendingConfirm.cmd, { confirm: pendingConfirm.nonce });
    pendingConfirm = null;
    $("confirm").className = "hidden";
    send(c);
  });
  $("btn-cancel").addEventListener("click", () => { pendingConfirm = null; $("confirm").className = "hidden"; message("cancelled: nothing sent", false); });
  $("btn-runs").addEventListener("click", loadRuns);
}

// ---- past runs -----------------------------------------------------------------------------------
async function loadRuns() {
  const r = await fetch("/api/runs", { credentials: "same-origin" });
  if (!r.ok) { message("runs: " + ((await r.json()).error || r.status), true); return; }
  const list = await r.json();
  const tb = document.querySelector("#runs-table tbody");
  tb.innerHTML = "";
  list.forEach((run) => {
    const tr = document.createElement("tr");
    const verdict = run.kind === "unreadable" ? run.error :
      (run.ok ? "PASS" : "FAIL") + ` (${run.verdicts - run.verdicts_failed}/${run.verdicts}` +
      (run.trips && run.trips.length ? ", TRIP" : "") + (run.interrupted ? ", interrupted" : "") + ")";
    const cells = [run.name, run.kind, verdict, run.controller || "", new Date(run.mtime * 1000).toLocaleString(), run.files.length];
    cells.forEach((c) => { const td = document.createElement("td"); td.textContent = c; tr.appendChild(td); });
    tr.children[2].className = run.ok ? "good" : "bad";
    tr.addEventListener("click", () => showRun(run));
    tb.appendChild(tr);
  });
}

function fileUrl(run, name) { return "/api/runs/file?id=" + encodeURIComponent(run.id) + "&name=" + encodeURIComponent(name); }

function showRun(run) {
  const d = $("run-detail");
  d.innerHTML = "";
  const h = document.createElement("h3"); h.textContent = run.name + ": " + (run.ok ? "PASS" : "FAIL"); d.appendChild(h);
  const ul = document.createElement("ul");
  (run.failures || []).concat(run.trips || []).forEach((t) => { const li = document.createElement("li"); li.textContent = t; ul.appendChild(li); });
  d.appendChild(ul);
  run.files.forEach((f) => {
    if (f.endsWith(".png") || f.endsWith(".svg")) {
      const img = document.createElement("img"); img.src = fileUrl(run, f); img.alt = f; img.className = "runplot"; d.appendChild(img);
    } else {
      const a = document.createElement("a"); a.href = fileUrl(run, f); a.textContent = f; a.target = "_blank"; d.appendChild(a);
      d.appendChild(document.createTextNode(" "));
    }
  });
}

makePlots();
S.data = emptyData();
wire();
connect();
loadRuns();
