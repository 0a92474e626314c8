"""What a run folder tells the analysis besides geometry: wall time, hole-opening step.

Wall-clock cost per step comes from ``summary.json`` (``wall_time_s`` divided by
``steps.final``, as written by ``silo-lmp run``; also ``wall_time``/``steps``) or,
failing that, from the ``Loop time of T on P procs for N steps`` lines of
``log.lammps`` (summed over all runs).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

#: summary.json keys tried for the total wall time (seconds); the runner writes "wall_time_s"
WALL_KEYS = ("wall_time_s", "wall_time", "wall_seconds")
#: summary.json keys tried for the step at which the hole opened; the runner writes steps.hole_opened
OPEN_KEYS = ("hole_opened", "open_step", "flow_start_step", "hole_open_step")
_LOOP = re.compile(r"Loop time of\s+([0-9.eE+-]+)\s+on\s+\d+\s+procs\s+for\s+(\d+)\s+steps")


def _summary(run_dir: Path) -> dict:
    p = run_dir / "summary.json"
    try:
        return json.loads(p.read_text()) if p.is_file() else {}
    except json.JSONDecodeError:
        return {}


def _find(d, keys):
    if not isinstance(d, dict):
        return None
    for k in keys:
        if isinstance(d.get(k), (int, float)):
            return float(d[k])
    for v in d.values():
        if isinstance(v, dict):
            r = _find(v, keys)
            if r is not None:
                return r
    return None


def wall_time_per_step(run_dir) -> float | None:
    """Wall-clock seconds per MD step of the run in ``run_dir``, or None if unknown."""
    run_dir = Path(run_dir)
    s = _summary(run_dir)
    wall = _find(s, WALL_KEYS)
    st = s.get("steps")
    steps = float(st["final"]) if isinstance(st, dict) and isinstance(st.get("final"), (int, float)) \
        else _find(s, ("steps", "total_steps", "n_steps"))
    if wall and steps:
        return wall / steps
    log = run_dir / "log.lammps"
    if log.is_file():
        t = n = 0.0
        for m in _LOOP.finditer(log.read_text(errors="replace")):
            t += float(m.group(1))
            n += int(m.group(2))
        if n > 0:
            return t / n
    return None


def open_step(run_dir) -> int | None:
    """Step at which the hole opened, if summary.json records it."""
    v = _find(_summary(Path(run_dir)), OPEN_KEYS)
    return int(v) if v is not None else None


def rest_window(run_dir) -> tuple[int, int] | None:
    """(settled step, hole-opening step) of a pile at rest, if summary.json records both (steps.settle, .hole_opened)
    and the scene dumped the settle phase (otherwise the dump's frame at the opening step has the hole open)."""
    summ = _summary(Path(run_dir))
    steps = summ.get("steps")
    if not isinstance(steps, dict):
        return None
    dump = ((summ.get("scene") or {}).get("outputs") or {}).get("dump")
    if isinstance(dump, dict) and "settle" not in (dump.get("phases") or ()):
        return None
    a, b = steps.get("settle"), steps.get("hole_opened")
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and b >= a:
        return int(a), int(b)
    return None


def final_step(run_dir) -> int | None:
    """Last step of the run (summary.json ``steps.final``), if recorded."""
    st = _summary(Path(run_dir)).get("steps")
    if isinstance(st, dict) and isinstance(st.get("final"), (int, float)):
        return int(st["final"])
    return None
