"""The console's view of the ops bus: pure data handling, no sockets, no clocks of its own.

Inputs (called by the LCM thread, under the caller's lock):
  * ``add_telemetry(sample_dict, now_s)``: one decoded ``telemetry_t`` (SVOC_TELEM, every N-th controller
    sample, N = ``svoc-rt --telemetry-decimate``, 20 by default: 1 kHz of simulated time).
  * ``add_status(role, status_dict, now_s)``: one ``status_t`` (SVOC_STATUS_RT / SVOC_STATUS_PLANT).
  * ``add_ack(kind, ack_dict, now_s)``: a ``setpoint_ack_t`` / ``reset_ack_t``.
Outputs (called by the web server's update tick):
  * ``frame(now_s)``: what changed since the previous frame (new plot points, the latest live values,
    status, acks, trips), a JSON-ready dict.
  * ``history()``: the whole plot window, for a page that just connected.

Decimation for the plots: one point per ``bucket_s`` (10 ms) of simulated time, the last telemetry
sample in the bucket. The bucket still filling is sent as a provisional last point (``provisional``
true in the frame's / history's points): the page replaces it with the next points it receives, so it
holds exactly one point per bucket (before, a frame taken mid-bucket made the page append the bucket
again: 1.2 - 2.8 points per bucket, depending on the lock-step rate). A page skips points it already
holds (t not newer than its last point), so history followed by frames never duplicates one.

Per message only what cannot wait is done (the grid estimator, the bucket); the live values are built
at frame time from the newest message and the plot point of a bucket once, when it closes or is sent
(1 kHz of telemetry, 25 frames/s: the per-message work is most of the console's CPU). Every plotted quantity is a one-cycle (20 ms) value (P, Q, rms current, rms
voltages, one-cycle frequency), low-pass by construction, so points every half cycle lose nothing an
operator can see; a 10 s window is 1000 points per series. The live values are not decimated: they are
the newest telemetry sample at the time of the frame, with its sample number.

Grid-emulator voltage: telemetry carries the instantaneous v_grid only. Its rms per phase is computed
here over the samples of the last nominal period (20 samples at 1 kHz for a 50 Hz grid: exact for a
50 Hz sinusoid). The grid frequency is estimated from the angle of the Clarke (alpha-beta) vector of
v_grid, unwrapped, from t - T to t (T the nominal period): exact for a balanced grid at any frequency,
and for an unbalanced one at 50 Hz (over a whole period the negative sequence adds no net rotation
while |V+| > |V-|); off nominal an unbalanced grid reads with an error of about (|V-|/|V+|)(df/f). Below 5 % of the nominal peak the angle is undefined and the estimate is None.

A new controller session (svoc-rt restarted: the sample counter goes back) clears the plot window and
increments ``session``; no telemetry for ``stale_after_s`` makes ``live.stale`` true.
"""

import collections
import math

PHASES = "abc"
# The codes are the consts of lcm_types/status_t.lcm, setpoint_ack_t.lcm and reset_ack_t.lcm
# (ConsoleUnit.EveryStatusAndAckCodeOfTheLcmDefinitionsHasAConsoleName checks that every one has a name here).
# The unit of each trip cause's value and limit; the names come from the programs' one table
# (svoc-sim --list-names, names.py): use_names() fills TRIP_CAUSES {code: (name, unit)} at start.
TRIP_UNITS = {0: "", 1: "A", 2: "V", 3: "V", 4: "V", 5: "Hz", 6: "samples", 7: "ms", 8: "cycles", 9: "", 10: "Hz"}
TRIP_CAUSES = {}
DEGRADED_BITS = {1: "mlockall refused", 2: "SCHED_FIFO refused", 4: "CPU affinity refused",
                 8: "stack/heap pre-fault failed"}
STATES = {0: "starting", 1: "running", 2: "safe", 3: "finished", 4: "failed"}
CTRL_MODES = {0: "synchronising", 1: "running", 2: "tripped"}
ESTIMATOR = {0: "off", 1: "one phase", 2: "two phases", 3: "all faulty"}
ACK_ERRORS = {
    "setpoint": {0: "ok", 1: "not finite", 2: "over rating", 3: "queue full", 4: "unauthenticated",
                 5: "bad MAC", 6: "replayed", 7: "stale"},
    "reset": {0: "ok", 1: "nothing was tripped", 2: "no measurements (plant / board down)", 3: "queue full", 4: "unauthenticated", 5: "bad MAC",
              6: "replayed", 7: "stale"},
}
STOP_CAUSES = {0: "", 1: "end reached", 2: "peer announced its end", 3: "signal", 4: "peer went silent",
               5: "failure"}
SERIES = ("p", "q", "i", "vpcc", "vgrid", "fosc", "fgrid")


def use_names(names):
    """Takes the trip-cause names of `names` (names.parse / names.load); a code without a unit here, or a
    unit without a name there, is a ValueError naming the codes (the two tables have diverged)."""
    causes = names["trip_causes"]
    if set(causes) != set(TRIP_UNITS):
        raise ValueError(f"trip causes: svoc-sim names codes {sorted(causes)}, the console has units for "
                         f"{sorted(TRIP_UNITS)}")
    TRIP_CAUSES.clear()
    TRIP_CAUSES.update({k: (causes[k], TRIP_UNITS[k]) for k in sorted(causes)})


def degraded_names(bits):
    return [name for bit, name in DEGRADED_BITS.items() if bits & bit]


class GridEstimator:
    """One-period rms and frequency of the grid-emulator voltage from decimated samples (see module doc)."""

    def __init__(self, f_nom_hz, v_nom_rms):
        self.period_s = 1.0 / f_nom_hz
        self.v_min_pk = 0.05 * v_nom_rms * math.sqrt(2.0)
        self.hist = collections.deque()  # (t_s, v[3], unwrapped angle or None)
        self.last_angle = None

    def reset(self):
        self.hist.clear()
        self.last_angle = None

    def add(self, t_s, v):
        if self.hist and (t_s - self.hist[-1][0] > 0.25 * self.period_s or t_s <= self.hist[-1][0]):
            self.reset()   # telemetry lost for more than a quarter period: the angle cannot be unwrapped
        alpha = (2.0 * v[0] - v[1] - v[2]) / 3.0
        beta = (v[1] - v[2]) / math.sqrt(3.0)
        mag = math.hypot(alpha, beta)
        ang = None
        if mag >= self.v_min_pk:
            raw = math.atan2(beta, alpha)
            if self.last_angle is None:
                ang = raw
            else:
                d = (raw - self.last_angle + math.pi) % (2.0 * math.pi) - math.pi
                ang = self.last_angle + d
        self.last_angle = ang
        self.hist.append((t_s, tuple(v), ang))
        # keep the samples of the last period, both ends: [t - T, t]
        while self.hist and self.hist[0][0] < t_s - self.period_s - 1e-9:
            self.hist.popleft()

    def _whole_period(self):
        h = self.hist
        return len(h) >= 3 and h[-1][0] - h[0][0] >= 0.95 * self.period_s

    def rms(self):
        """Rms per phase over [t - T, t]: each sample weighted by the time since the one before, so a
        lost telemetry message widens its neighbour instead of biasing the mean; exact for a sinusoid
        at the nominal frequency when none is lost. None until a whole period is held."""
        h = self.hist
        if not self._whole_period():
            return [None, None, None]
        span = h[-1][0] - h[0][0]
        acc = [0.0, 0.0, 0.0]
        for j in range(1, len(h)):
            w = h[j][0] - h[j - 1][0]
            for k in range(3):
                acc[k] += w * h[j][1][k] ** 2
        return [math.sqrt(a / span) for a in acc]

    def frequency_hz(self):
        """Mean frequency over the window (first to last sample); None without a valid angle throughout."""
        if not self._whole_period() or any(s[2] is None for s in self.hist):
            return None
        (t0, _, a0), (t1, _, a1) = self.hist[0], self.hist[-1]
        if t1 <= t0:
            return None
        return (a1 - a0) / (2.0 * math.pi * (t1 - t0))


class ConsoleView:
    def __init__(self, f_nom_hz=50.0, v_nom_rms=50.0, window_s=10.0, bucket_s=0.01, stale_after_s=1.0,
                 max_events=200):
        self.window_s = window_s
        self.bucket_s = bucket_s
        self.stale_after_s = stale_after_s
        self.grid = GridEstimator(f_nom_hz, v_nom_rms)
        self.session = 0
        self.points = collections.deque()   # (t_s, {series: value or [a, b, c]})
        self.new_points = []                # since the last frame
        self.reset_plots = False            # tell the page to drop its window (new session)
        self.pending = None                 # the newest telemetry message (its bucket still filling)
        self.pending_dirty = False          # it changed since the last frame
        self.live_msg = None                # the message the live values were last built from
        self.live_cache = None              # (message, live dict, plot point) built from it
        self.live_rx_s = None
        self.last_sample = None
        self.last_bucket = None
        self.telemetry_count = 0
        self.telemetry_lost = 0             # gaps in SVOC_TELEM's seq seen by the console (UDP loss here)
        self.last_seq = None
        self.status = {}                    # role -> (dict, rx time)
        self.events = collections.deque(maxlen=max_events)   # acks, trips, session changes
        self.event_seq = 0
        self.sent_event_seq = 0
        self.trip_seen = {}                 # role -> trip_sample of the last trip logged

    # ---- inputs -------------------------------------------------------------------------------
    def add_telemetry(self, m, now_s):
        sample = m["sample"]
        if self.last_sample is not None and sample < self.last_sample:
            self._new_session(now_s, sample)
        elif self.last_seq is not None and m["seq"] > self.last_seq + 1:
            self.telemetry_lost += m["seq"] - self.last_seq - 1
        self.last_sample = sample
        self.last_seq = m["seq"]
        self.telemetry_count += 1
        t = m["t_s"]
        bucket = math.floor(t / self.bucket_s)
        if self.pending is not None and bucket != self.last_bucket:
            self._close_bucket(t)   # its last sample's point, with the grid estimates as of that sample
        self.grid.add(t, m["v_grid_v"])
        self.last_bucket = bucket
        self.pending = m
        self.pending_dirty = True
        self.live_rx_s = now_s

    def _point(self, m):
        """The plot point of one telemetry message, with the grid estimates as of now (call it before the
        next sample reaches the estimator)."""
        return (m["t_s"], {"p": list(m["p_w"]), "q": list(m["q_var"]), "i": list(m["i_inv_rms_a"]),
                           "vpcc": list(m["v_pcc_rms_v"]), "vgrid": self.grid.rms(), "fosc": m["freq_hz"],
                           "fgrid": self.grid.frequency_hz()})

    def _close_bucket(self, t_next):
        """The pending message's point joins the window; the window keeps window_s before t_next, the
        first sample of the next bucket (as the page trims: before its newest point)."""
        pt = self._point(self.pending)
        self.points.append(pt)
        self.new_points.append(pt)
        self.pending = None
        while self.points and self.points[0][0] < t_next - self.window_s:
            self.points.popleft()

    def _live(self):
        m = self.pending if self.pending is not None else self.live_msg
        if m is None:
            return None
        self.live_msg = m
        if self.live_cache is not None and self.live_cache[0] is m:
            return self.live_cache[1]
        pt = self._point(m) if m is self.pending else (m["t_s"], self.live_cache[1])
        vals = pt[1]
        live = {
            "sample": m["sample"], "t_s": m["t_s"], "utime": m["utime"], "seq": m["seq"],
            "p": vals["p"], "q": vals["q"], "i": vals["i"], "vpcc": vals["vpcc"], "vgrid": vals["vgrid"],
            "fosc": m["freq_hz"], "fgrid": vals["fgrid"],
            "v_dc": m["v_dc_v"], "mode": m["mode"], "mode_name": CTRL_MODES.get(m["mode"], str(m["mode"])),
            "estimator": m["estimator"], "estimator_name": ESTIMATOR.get(m["estimator"], str(m["estimator"])),
            "gates": bool(m["gates_enabled"]), "limiting": [bool(x) for x in m["limiting"]],
            "faulty": [bool(x) for x in m["faulty"]], "p_target": list(m["p_target_w"]),
            "q_target": list(m["q_target_var"]), "p_applied": list(m["p_applied_w"]),
            "q_applied": list(m["q_applied_var"]), "dropped": m["dropped"], "overruns": m["overruns"],
        }
        self.live_cache = (m, live, pt)
        return live

    def _new_session(self, now_s, sample):
        self.session += 1
        self.points.clear()
        self.new_points = []
        self.pending = None
        self.pending_dirty = False
        self.reset_plots = True
        self.last_bucket = None
        self.last_seq = None
        self.grid.reset()
        self._event(now_s, "session", f"new controller session {self.session} (sample counter back to {sample})")

    def add_status(self, role, s, now_s):
        self.status[role] = (s, now_s)
        cause = s.get("trip_cause", 0)
        if cause and self.trip_seen.get(role) != s.get("trip_sample"):
            self.trip_seen[role] = s.get("trip_sample")
            name, unit = TRIP_CAUSES.get(cause, (f"cause {cause}", ""))
            ph = s.get("trip_phase", -1)
            where = f" phase {PHASES[ph]}" if 0 <= ph < 3 else ""
            self._event(now_s, "trip", f"{role} TRIP: {name}{where}: value {s.get('trip_value'):.4g} {unit} "
                        f"(limit {s.get('trip_limit'):.4g} {unit}) at sample {s.get('trip_sample')}",
                        cause=cause, cause_name=name, phase=ph, value=s.get("trip_value"),
                        limit=s.get("trip_limit"), unit=unit, sample=s.get("trip_sample"))
        elif not cause:
            self.trip_seen.pop(role, None)

    def add_ack(self, kind, a, now_s):
        err = a.get("error", 0)
        words = ACK_ERRORS.get(kind, {}).get(err, f"error {err}")
        ok = bool(a.get("accepted"))
        self._event(now_s, "ack", f"{kind} ack seq {a.get('seq')}: {'accepted' if ok else 'REJECTED: ' + words}"
                    f" (sample {a.get('sample')})", accepted=ok, error=err, error_name=words, ack=kind)

    def _event(self, now_s, kind, text, **extra):
        self.event_seq += 1
        self.events.append(dict(seq=self.event_seq, wall_s=now_s, kind=kind, text=text, **extra))

    # ---- outputs ------------------------------------------------------------------------------
    @staticmethod
    def _columns(points, provisional=False):
        out = {"t": [p[0] for p in points]}
        for k in SERIES:
            out[k] = [p[1][k] for p in points]
        out["provisional"] = provisional   # the last point is the bucket still filling (replaced later)
        return out

    def _open_point(self):
        """The plot point of the bucket still filling (the same values as the live ones), or None."""
        if self.pending is None:
            return None
        self._live()
        return self.live_cache[2]

    def _status_out(self, now_s):
        out = {}
        for role, (s, rx) in self.status.items():
            d = dict(s)
            d["age_s"] = now_s - rx
            d["state_name"] = STATES.get(d.get("state"), str(d.get("state")))
            d["degraded_names"] = degraded_names(d.get("degraded", 0))
            name, unit = TRIP_CAUSES.get(d.get("trip_cause", 0), ("?", ""))
            d["trip_name"], d["trip_unit"] = name, unit
            d["stop_cause_name"] = STOP_CAUSES.get(d.get("stop_cause", 0), "")
            out[role] = d
        return out

    def frame(self, now_s):
        live = self._live()
        live = dict(live) if live else None
        if live is not None:
            live["age_s"] = now_s - self.live_rx_s
            live["stale"] = live["age_s"] > self.stale_after_s
        events = [e for e in self.events if e["seq"] > self.sent_event_seq]
        self.sent_event_seq = self.event_seq
        pts, provisional = list(self.new_points), False
        if self.pending_dirty and self.pending is not None:
            pts.append(self._open_point())
            provisional = True
        self.pending_dirty = False
        f = {"type": "frame", "session": self.session, "reset": self.reset_plots,
             "points": self._columns(pts, provisional), "live": live, "status": self._status_out(now_s),
             "events": events, "telemetry_count": self.telemetry_count,
             "telemetry_lost": self.telemetry_lost}
        self.new_points = []
        self.reset_plots = False
        return f

    def history(self, now_s):
        pts, opened = list(self.points), self._open_point()
        if opened is not None:
            pts.append(opened)
        return {"type": "history", "session": self.session, "window_s": self.window_s,
                "points": self._columns(pts, opened is not None), "events": list(self.events),
                "status": self._status_out(now_s)}
