"""Past runs: output folders of svoc-sim / svoc-log-report (``metrics.json``) and svoc-envelope
(``results.json``) under the configured roots, with their verdicts and plots. Read-only.

A folder counts as a run if it holds one of these files (they are written last, so a folder holding
one holds a complete set). Hidden folders (the writers' staging folders) are skipped. Files are
served only from a listed run folder (or its ``plots/``), only of the listed kinds, by name: no path
from the browser is joined onto the file system.
"""

import json
import os

SERVED = (".png", ".md", ".json", ".csv", ".svg")
MAX_RUNS = 300
MAX_DEPTH = 4


def _summary_metrics(m):
    verdicts = m.get("verdicts") or []
    judged = [v for v in verdicts if v.get("judged", True)]
    failed = [v for v in judged if not v.get("ok")]
    return {
        "kind": "run", "ok": bool(m.get("ok")), "scenario": m.get("scenario"), "controller": m.get("controller"),
        "solver": m.get("solver"), "label": m.get("label"), "interrupted": m.get("interrupted"),
        "verdicts": len(judged), "verdicts_failed": len(failed),
        "failures": [f"{v.get('criterion')} {v.get('window')} phase {v.get('phase')}: {v.get('value')} "
                     f"{v.get('op')} {v.get('limit')} {v.get('unit', '')}".strip() for v in failed[:10]],
        "trips": [f"{t.get('cause')} phase {t.get('phase')} at {t.get('t_s')} s: {t.get('value')} "
                  f"(limit {t.get('limit')})" for t in (m.get("trips") or [])],
    }


def _summary_envelope(m):
    c = m.get("counts") or {}
    return {
        "kind": "envelope", "ok": c.get("failed", 1) == 0 and c.get("incomplete", 1) == 0,
        "scenario": m.get("matrix"), "controller": m.get("controller"), "solver": m.get("solver"),
        "label": m.get("description"), "interrupted": None,
        "verdicts": c.get("cases", 0), "verdicts_failed": c.get("failed", 0) + c.get("incomplete", 0),
        "failures": [f"{k['name']}: {'; '.join(k.get('failures', [])[:2])}" for k in m.get("cases", [])
                     if not k.get("ok")][:10],
        "trips": [],
    }


def _files(folder):
    out = []
    for sub in ("", "plots"):
        d = os.path.join(folder, sub)
        try:
            names = sorted(os.listdir(d))
        except OSError:
            continue
        for n in names:
            if n.endswith(SERVED) and not n.startswith(".") and os.path.isfile(os.path.join(d, n)):
                out.append(os.path.join(sub, n) if sub else n)
    return out


def scan(roots):
    """Every run folder under the roots, newest first: [{id, root, path, name, mtime, ...summary}]."""
    runs = []
    for ri, root in enumerate(roots):
        root = os.path.abspath(root)
        if not os.path.isdir(root):
            continue
        for dirpath, dirnames, filenames in os.walk(root):
            depth = os.path.relpath(dirpath, root).count(os.sep)
            dirnames[:] = sorted(d for d in dirnames if not d.startswith(".") and depth < MAX_DEPTH)
            for marker, summarise in (("metrics.json", _summary_metrics), ("results.json", _summary_envelope)):
                if marker not in filenames:
                    continue
                path = os.path.join(dirpath, marker)
                try:
                    with open(path) as f:
                        info = summarise(json.load(f))
                    mtime = os.path.getmtime(path)
                except (OSError, ValueError, TypeError, KeyError, AttributeError) as e:
                    info = {"kind": "unreadable", "ok": False, "error": f"{marker}: {e}"}
                    mtime = 0.0
                rel = os.path.relpath(dirpath, root)
                info.update(id=f"{ri}:{rel}", root=root, path=dirpath, name=rel if rel != "." else os.path.basename(root),
                            mtime=mtime, files=_files(dirpath))
                runs.append(info)
                break
    runs.sort(key=lambda r: r["mtime"], reverse=True)
    return runs[:MAX_RUNS]


def resolve_file(runs, run_id, name):
    """The absolute path of file `name` of run `run_id`, only if scan() listed it; else None."""
    for r in runs:
        if r["id"] == run_id and name in r["files"]:
            return os.path.join(r["path"], name)
    return None
