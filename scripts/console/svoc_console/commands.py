"""Page commands -> svoc-fault argument vectors. Pure: no processes, no clocks of its own.

The console injects faults and setpoints only by running ``svoc-fault`` as a child process (never
through a shell), so the limits (``config/bench.toml``), the arming rule, the input ranges and the
command signing are svoc-fault's own, unchanged. This module only turns a JSON command into argv:

* every field is type-checked (a JSON number, finite, not a boolean; phases from ``a b c``; presets
  only from the list ``svoc-fault list`` printed), and formatted by this module with its unit
  (``0.1pu``, ``1.5s``, ``600W``), so no text from the browser reaches the command line as such;
* options are passed as ``--name=value`` so a negative value cannot be taken for an option;
* the ranges (residual [0, 1.2] pu, durations >= 0, |S| <= rating, ...) are NOT repeated here:
  svoc-fault checks them and its message (exit 2, "nothing sent") is shown on the page.

A malformed command raises ``CommandError`` naming the field and what is allowed.

Real targets (``scpi-tcp``, ``scpi-serial``) need a confirmation: ``Confirmations`` issues a one-time
nonce bound to the exact argv after a ``--dry-run`` was shown to the operator; only a command carrying
that nonce, within ``ttl_s``, runs with ``--arm``.
"""

import hashlib
import math
import re
import secrets

PHASE_RE = re.compile(r"^[abc]{1,3}$")
RESIDUAL_UNITS = {"pu": "pu", "%": "%", "V": "V"}
KINDS = ("sag", "clear", "run", "setpoint", "reset", "status")
REAL_TARGETS = ("scpi-tcp", "scpi-serial")


class CommandError(ValueError):
    pass


def _number(cmd, key, required=True):
    if key not in cmd or cmd[key] is None or cmd[key] == "":
        if required:
            raise CommandError(f"{key}: required (a number)")
        return None
    v = cmd[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CommandError(f"{key}: {v!r} is not a number")
    if not math.isfinite(v):
        raise CommandError(f"{key}: {v!r} is not a finite number")
    return float(v)


def _fmt(x):
    return f"{x:.10g}"


def _phases(cmd, key="phases", default=None):
    p = cmd.get(key, default)
    if not isinstance(p, str) or not PHASE_RE.match(p) or len(set(p)) != len(p):
        raise CommandError(f"{key}: {p!r} is not a phase set (allowed: a, b, c, ab, bc, ca, abc)")
    return p


def _sag(cmd):
    argv = ["sag", _phases(cmd)]
    unit = cmd.get("unit", "pu")
    if unit not in RESIDUAL_UNITS:
        raise CommandError(f"unit: {unit!r} (allowed: pu, %, V)")
    res = _number(cmd, "residual", required=False)
    if res is not None:
        argv.append(_fmt(res) + RESIDUAL_UNITS[unit])
    for key, opt, suffix in (("for_s", "--for", "s"), ("ramp_s", "--ramp", "s"), ("jump_deg", "--jump", "deg"),
                             ("freq_hz", "--freq", "Hz")):
        v = _number(cmd, key, required=False)
        if v is not None:
            argv.append(f"{opt}={_fmt(v)}{suffix}")
    if res is None and len(argv) == 2:
        raise CommandError("residual: required (or a phase jump / frequency)")
    return argv


def _clear(cmd):
    argv = ["clear", _phases(cmd, default="abc")]
    ramp = _number(cmd, "ramp_s", required=False)
    if ramp is not None:
        argv.append(f"--ramp={_fmt(ramp)}s")
    return argv


def _run(cmd, presets):
    name = cmd.get("preset")
    if not isinstance(name, str) or name not in presets:
        shown = ", ".join(sorted(presets)[:6]) + (", ..." if len(presets) > 6 else "")
        raise CommandError(f"preset: {name!r} is not a preset of `svoc-fault list` ({shown})")
    return ["run", name]


def _triple(cmd, key, unit):
    v = cmd.get(key)
    if not isinstance(v, list) or len(v) != 3:
        raise CommandError(f"{key}: three numbers a, b, c")
    out = []
    for k, x in enumerate(v):
        out.append(_fmt(_number({f"{key}[{'abc'[k]}]": x}, f"{key}[{'abc'[k]}]")) + unit)
    return ",".join(out)


def _setpoint(cmd):
    argv = ["setpoint"]
    if "p_phase" in cmd or "q_phase" in cmd:
        if "p_phase" in cmd:
            argv.append("--p-phase=" + _triple(cmd, "p_phase", "W"))
        if "q_phase" in cmd:
            argv.append("--q-phase=" + _triple(cmd, "q_phase", "var"))
    else:
        p = _number(cmd, "p_w", required=False)
        q = _number(cmd, "q_var", required=False)
        if p is None and q is None:
            raise CommandError("p_w / q_var: give P* and/or Q* (W, var)")
        if p is not None:
            argv.append(f"--p={_fmt(p)}W")
        if q is not None:
            argv.append(f"--q={_fmt(q)}var")
    return argv


def build_argv(cmd, presets):
    """The svoc-fault subcommand and its arguments for one page command (without target options)."""
    if not isinstance(cmd, dict):
        raise CommandError("command: a JSON object")
    kind = cmd.get("cmd")
    if kind not in KINDS:
        raise CommandError(f"cmd: {kind!r} (allowed: {', '.join(KINDS)})")
    if kind == "sag":
        return _sag(cmd)
    if kind == "clear":
        return _clear(cmd)
    if kind == "run":
        return _run(cmd, presets)
    if kind == "setpoint":
        return _setpoint(cmd)
    return [kind]


def parse_presets(list_output):
    """Preset names from `svoc-fault list` (indented lines: name, description)."""
    names = []
    for line in list_output.splitlines():
        if line.startswith("  ") and line.strip():
            names.append(line.split()[0])
    return names


class Confirmations:
    """One-time confirmation nonces for real targets, bound to an argv, valid ttl_s (clock injected)."""

    def __init__(self, clock, ttl_s=60.0):
        self.clock = clock
        self.ttl_s = ttl_s
        self.pending = {}  # nonce -> (argv digest, expiry)

    @staticmethod
    def _digest(argv):
        return hashlib.sha256("\0".join(argv).encode()).hexdigest()

    def issue(self, argv):
        now = self.clock()
        self.pending = {n: v for n, v in self.pending.items() if v[1] > now}
        nonce = secrets.token_urlsafe(16)
        self.pending[nonce] = (self._digest(argv), now + self.ttl_s)
        return nonce

    def redeem(self, nonce, argv):
        """True once for a nonce issued for this very argv and not expired; the nonce is consumed."""
        entry = self.pending.pop(nonce, None) if isinstance(nonce, str) else None
        if entry is None:
            return False, "confirmation unknown or already used: run the command again to get a new dry run"
        digest, expiry = entry
        if self.clock() > expiry:
            return False, f"confirmation expired (older than {self.ttl_s:.0f} s): run the command again"
        if digest != self._digest(argv):
            return False, "confirmation was for a different command: run the command again"
        return True, ""
