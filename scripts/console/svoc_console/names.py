"""The names the console shows for codes that have one in the programs' one table of names
(rt_app/common/names.hpp): the trip causes of status_t, and the controller and solver names. The console
keeps no copy of them: it reads them from ``svoc-sim --list-names`` at start (``load``), the same table
scripts/report.py reads.

``parse(text)``: the listing as a dict {"controllers": [...], "solvers": [...], "trip_causes": {code: name}}.
``load(sim_bin)``: runs ``sim_bin --list-names`` and parses it; NamesError naming what failed.
"""
import subprocess


class NamesError(Exception):
    pass


def parse(text):
    out = {"controllers": [], "solvers": [], "trip_causes": {}}
    for line in text.splitlines():
        key, _, rest = line.partition(" ")
        if key in ("controllers", "solvers"):
            out[key] = rest.split()
        elif key == "trip_cause":
            code, _, name = rest.partition(" ")
            if not code.isdigit() or not name:
                raise NamesError(f"--list-names: bad trip_cause line {line!r}")
            out["trip_causes"][int(code)] = name
    if not out["controllers"] or not out["solvers"] or not out["trip_causes"]:
        raise NamesError("--list-names printed no controller, solver or trip-cause names")
    return out


def load(sim_bin):
    try:
        r = subprocess.run([sim_bin, "--list-names"], capture_output=True, text=True, timeout=30, check=False)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise NamesError(f"{sim_bin} --list-names: {e}") from e
    if r.returncode != 0:
        raise NamesError(f"{sim_bin} --list-names failed (exit {r.returncode}): {r.stderr.strip()}")
    try:
        return parse(r.stdout)
    except NamesError as e:
        raise NamesError(f"{sim_bin} {e}") from e
