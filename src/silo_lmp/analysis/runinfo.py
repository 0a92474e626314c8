"""What a run folder tells the analysis besides geometry: wall time per step, the pile at rest.

Everything comes from the typed run summary (``RunFolder.summary``, docs/CONTRACTS.md);
for a folder without one, the wall time comes from the ``Loop time of T on P procs
for N steps`` lines of its LAMMPS log (summed over all runs).
"""

from __future__ import annotations

from pathlib import Path

from ..run_folder import RunFolder
from ..run_folder.lammps_log import runs_in


def loop_time_per_step(log_file: str | Path) -> float | None:
    """Wall-clock seconds per step from a LAMMPS log's ``Loop time`` lines (None if it has none)."""
    p = Path(log_file)
    if not p.is_file():
        return None
    runs = runs_in(p.read_text(errors="replace"))
    n = sum(r.steps for r in runs)
    return sum(r.loop_time for r in runs) / n if n > 0 else None


def wall_time_per_step(run: RunFolder) -> float | None:
    """Wall-clock seconds per MD step of ``run``: from its summary, else its LAMMPS log; None if unknown."""
    if run.has_summary:
        w = run.summary.wall_time_per_step
        if w:
            return w
    return loop_time_per_step(run.log_file)


def rest_window(run: RunFolder) -> tuple[int, int] | None:
    """(settled step, hole-opening step) of the pile at rest, if the summary records both and the
    scene dumped the settle phase (otherwise the dump's frame at the opening step has the hole open)."""
    if not run.has_summary:
        return None
    s = run.summary
    a, b = s.steps.settle, s.steps.hole_opened
    if not s.dumps_settle or a is None or b is None or b < a:
        return None
    return a, b
