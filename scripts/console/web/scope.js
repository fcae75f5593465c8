// svoc-console page: the plots, as ONE canvas with a strip chart per plot that scrolls.
//
// A draw does not redraw the 10 s window: it shifts each plot area's image left by the whole pixel
// columns the newest point moved (drawImage through a second canvas), clears the strip on the right
// from the last point that was final at the previous draw, and draws only the points in that strip
// (a few per series at 25 updates/s). The whole window is drawn again only when a y range changes, at
// a new session or when the window is resized. Columns are fixed in simulated time (column c holds
// [c, c + 1) * window / width), so a shift is a whole number of columns and a point lands on the same
// x whether it was drawn now or in a full redraw.
//
// The x axis is the time before the newest sample (-10 s ... 0): static, drawn once; the newest
// sample's own time is in the live section. Y ranges are rounded out to ticks and kept while the data
// stays inside and spans at least a third of them, so a steady run never redraws the whole window.

const BG = "#fff", GRID = "#e6e6e6", AXIS = "#555", FONT = "11px sans-serif", TITLE_FONT = "bold 12px sans-serif";
const LEFT = 62, RIGHT = 10, TOP = 22, BOTTOM = 18;

function niceStep(span) {
  const raw = span / 4, p = Math.pow(10, Math.floor(Math.log10(raw))), m = raw / p;
  return (m <= 1 ? 1 : m <= 2 ? 2 : m <= 2.5 ? 2.5 : m <= 5 ? 5 : 10) * p;
}

function decimals(step) { return Math.max(0, Math.min(6, -Math.floor(Math.log10(step) + 1e-9))); }

export class Scope {
  // plots: [{ key, title, minSpan, series: [{ label, color, dash }] }]; data: { t: [], key: [[...], ...] }
  constructor(canvas, plots, windowS) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d", { alpha: false });
    this.plots = plots;
    this.windowS = windowS;
    this.full = true;
    this.stats = { full: 0, incremental: 0, pointsDrawn: 0 };
  }

  resize(width, plotHeight) {
    const dpr = window.devicePixelRatio || 1;
    this.dpr = dpr;
    this.w = width;
    this.ph = plotHeight;
    this.canvas.style.width = width + "px";
    this.canvas.style.height = plotHeight * this.plots.length + "px";
    this.canvas.width = Math.round(width * dpr);
    this.canvas.height = Math.round(plotHeight * this.plots.length * dpr);
    this.back = document.createElement("canvas");
    this.back.width = this.canvas.width;
    this.back.height = this.canvas.height;
    this.bctx = this.back.getContext("2d", { alpha: false });
    this.cols = width - LEFT - RIGHT;   // one column per CSS pixel
    this.tc = this.windowS / this.cols;
    this.full = true;
  }

  setWindow(windowS) {
    if (windowS !== this.windowS) { this.windowS = windowS; this.tc = windowS / this.cols; this.full = true; }
  }

  clear() { this.full = true; }

  area(i) { const top = i * this.ph; return { x0: LEFT, x1: this.w - RIGHT, y0: top + TOP, y1: top + this.ph - BOTTOM, top: top }; }

  // y range of plot i over the held window: the current one kept while it fits, else new ticks
  range(i, data) {
    const p = this.plots[i], cols = data[p.key];
    let lo = Infinity, hi = -Infinity;
    for (const a of cols) for (let j = 0; j < a.length; j++) { const v = a[j]; if (v !== null && v < lo) lo = v; if (v !== null && v > hi) hi = v; }
    const r = p.range;
    if (lo > hi) return r || (p.range = [0, 1, 0.25]);   // no value yet: a fixed range, no redraw per draw
    if (r && lo >= r[0] && hi <= r[1] && (hi - lo) >= (r[1] - r[0]) / 3) return r;
    const mid = (lo + hi) / 2;
    let span = Math.max(hi - lo, p.minSpan || 0, 1e-6 * Math.abs(mid), 1e-9);
    lo = Math.min(lo, mid - span / 2); hi = Math.max(hi, mid + span / 2);
    const step = niceStep(span * 1.2);
    return [Math.floor((lo - 0.1 * span) / step) * step, Math.ceil((hi + 0.1 * span) / step) * step, step];
  }

  // draw the held data: data.t ascending (s), data[key][series][j] the value at t[j] or null
  draw(data) {
    const n = data.t.length;
    if (!n) { if (this.full) this.frame(); this.lastN = undefined; return; }
    const N = Math.floor(data.t[n - 1] / this.tc);
    let full = this.full || this.lastN === undefined || N < this.lastN || N - this.lastN >= this.cols;
    const ranges = this.plots.map((_, i) => this.range(i, data));
    ranges.forEach((r, i) => { if (r !== this.plots[i].range) { this.plots[i].range = r; full = true; } });
    this.N = N;
    if (full) {
      this.frame();
      this.plots.forEach((_, i) => this.strip(i, data, -Infinity, 0));
      this.stats.full++;
    } else {
      const dx = N - this.lastN;
      // through a second canvas: a canvas drawn onto itself is copied whole first, in software
      // ~8 ms per drawImage at this size; canvas -> back -> canvas is < 1 ms for all plots
      if (dx > 0) { this.bctx.clearRect(0, 0, this.back.width, this.back.height); this.bctx.drawImage(this.canvas, 0, 0); }
      this.plots.forEach((_, i) => {
        const a = this.area(i), d = this.dpr;
        if (dx > 0) {
          this.ctx.drawImage(this.back, (a.x0 + dx) * d, a.y0 * d, (a.x1 - a.x0 - dx) * d, (a.y1 - a.y0) * d,
                             a.x0, a.y0, a.x1 - a.x0 - dx, a.y1 - a.y0);
        }
        this.strip(i, data, this.tFrom, dx);
      });
      this.stats.incremental++;
    }
    this.full = false;
    this.lastN = N;
    // next time, from the last point that is final now: a provisional last point is replaced
    this.tFrom = data.provisional && n > 1 ? data.t[n - 2] : data.t[n - 1];
  }

  x(t, a) { return a.x1 - (this.N + 1) + t / this.tc; }
  y(v, a, r) { return a.y1 - (v - r[0]) / (r[1] - r[0]) * (a.y1 - a.y0); }

  // clear plot i right of the time tFrom (-Infinity: all) and draw its grid and series there
  strip(i, data, tFrom, dx) {
    const ctx = this.ctx, a = this.area(i), p = this.plots[i], r = p.range, t = data.t;
    // the segment ending at the first point >= tFrom changes too: start one column left of it,
    // and at least at the columns that scrolled in
    let xs = tFrom === -Infinity ? a.x0 : Math.floor(this.x(tFrom, a)) - 1;
    xs = Math.max(a.x0, Math.min(xs, a.x1 - dx));
    ctx.save();
    ctx.beginPath();
    ctx.rect(xs, a.y0, a.x1 - xs, a.y1 - a.y0);
    ctx.clip();
    ctx.fillStyle = BG;
    ctx.fillRect(xs, a.y0, a.x1 - xs, a.y1 - a.y0);
    ctx.strokeStyle = GRID;
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let v = r[0]; v <= r[1] + r[2] / 2; v += r[2]) { const y = Math.round(this.y(v, a, r)) + 0.5; ctx.moveTo(xs, y); ctx.lineTo(a.x1, y); }
    ctx.stroke();
    // the first point to draw: the last one left of the strip (its segment crosses into it)
    const tStart = (xs - a.x1 + this.N + 1) * this.tc;
    let j0 = t.length - 1;
    while (j0 > 0 && t[j0] >= tStart) j0--;
    const cols = data[p.key];
    p.series.forEach((s, m) => {
      const v = cols[m];
      ctx.strokeStyle = s.color;
      ctx.lineWidth = 1;   // 1 px: Skia's hairline, far cheaper in software than a wider stroke
      if (s.dash) { ctx.setLineDash(s.dash); ctx.lineDashOffset = (t[j0] / this.tc) % (s.dash[0] + s.dash[1]); } else ctx.setLineDash([]);
      ctx.beginPath();
      let pen = false;
      for (let j = j0; j < t.length; j++) {
        if (v[j] === null || v[j] === undefined) { pen = false; continue; }
        const X = this.x(t[j], a), Y = this.y(v[j], a, r);
        if (pen) ctx.lineTo(X, Y); else { ctx.moveTo(X, Y); pen = true; }
      }
      ctx.stroke();
      this.stats.pointsDrawn += t.length - j0;
    });
    ctx.restore();
  }

  // titles, legends, axes and their labels: everything outside the plot areas
  frame() {
    const ctx = this.ctx, d = this.dpr;
    ctx.setTransform(d, 0, 0, d, 0, 0);
    ctx.setLineDash([]);
    ctx.fillStyle = BG;
    ctx.fillRect(0, 0, this.w, this.ph * this.plots.length);
    this.plots.forEach((p, i) => {
      const a = this.area(i);
      ctx.font = TITLE_FONT; ctx.fillStyle = "#222"; ctx.textAlign = "left"; ctx.textBaseline = "alphabetic";
      ctx.fillText(p.title, a.x0, a.top + 14);
      let x = a.x0 + ctx.measureText(p.title).width + 16;
      ctx.font = FONT;
      p.series.forEach((s) => {
        ctx.strokeStyle = s.color; ctx.lineWidth = 2; ctx.setLineDash(s.dash || []);
        ctx.beginPath(); ctx.moveTo(x, a.top + 10.5); ctx.lineTo(x + 16, a.top + 10.5); ctx.stroke();
        ctx.setLineDash([]);
        ctx.fillStyle = "#333"; ctx.fillText(s.label, x + 20, a.top + 14);
        x += 28 + ctx.measureText(s.label).width;
      });
      ctx.strokeStyle = AXIS; ctx.lineWidth = 1;
      ctx.strokeRect(a.x0 - 0.5, a.y0 - 0.5, a.x1 - a.x0 + 1, a.y1 - a.y0 + 1);
      ctx.fillStyle = "#444"; ctx.textBaseline = "middle"; ctx.textAlign = "right";
      const r = p.range;
      if (r) {
        const dec = decimals(r[2]);
        for (let v = r[0]; v <= r[1] + r[2] / 2; v += r[2]) ctx.fillText(v.toFixed(dec), a.x0 - 5, this.y(v, a, r));
      }
      ctx.textBaseline = "top"; ctx.textAlign = "center";
      for (let s = 0; s <= this.windowS; s += 2) ctx.fillText(s === 0 ? "0 s" : "-" + s, a.x1 - s / this.tc, a.y1 + 3);
    });
  }
}
