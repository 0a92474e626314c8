"""The recycler's exit log (``exits.log``, written by ``fix silo/recycle``) and its one parser.

Format (docs/CONTRACTS.md): line 1 ``# silo-lmp exit log v1``, comment lines starting with
``#`` (``# columns: step id x vx vy``), then one exit per line: the step (integer >= 0),
the grain id (>= 1), the crossing abscissa x and the velocity vx vy (finite; length and
length / time). ``read_exit_rows`` returns the rows as tuples; ``analysis.exits`` builds its
``ExitEvents`` on them.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from .errors import ExitLogError

#: first line of an exit log
EXIT_LOG_MAGIC = "# silo-lmp exit log v1"
#: column names of an exit log, in order
EXIT_LOG_COLUMNS = ("step", "id", "x", "vx", "vy")


def parse_exit_lines(lines, source: str = "exit log") -> list[tuple[int, int, float, float, float]]:
    """The exit rows (step, id, x, vx, vy) of the lines of an exit log; ExitLogError naming
    ``source`` and the line for a wrong header, wrong column count or a bad field."""
    it = iter(lines)
    first = next(it, "").rstrip("\n")
    if first.strip() != EXIT_LOG_MAGIC:
        raise ExitLogError(f"{source}: line 1 is {first[:60]!r}, expected {EXIT_LOG_MAGIC!r}")
    rows = []
    for ln, line in enumerate(it, start=2):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            if s.startswith("# columns:"):
                cols = tuple(s.split(":", 1)[1].split())
                if cols != EXIT_LOG_COLUMNS:
                    raise ExitLogError(f"{source}: line {ln}: columns {cols}, expected {EXIT_LOG_COLUMNS}")
            continue
        parts = s.split()
        if len(parts) != len(EXIT_LOG_COLUMNS):
            raise ExitLogError(f"{source}: line {ln}: {len(parts)} fields, expected {len(EXIT_LOG_COLUMNS)} "
                               f"({' '.join(EXIT_LOG_COLUMNS)}); truncated file?")
        try:
            row = (int(parts[0]), int(parts[1]), float(parts[2]), float(parts[3]), float(parts[4]))
        except ValueError:
            raise ExitLogError(f"{source}: line {ln}: non-numeric field in {s[:60]!r}") from None
        if row[0] < 0 or row[1] < 1 or not all(math.isfinite(v) for v in row[2:]):
            raise ExitLogError(f"{source}: line {ln}: {s[:60]!r}: expected a step >= 0, a grain id >= 1 and "
                               "finite x vx vy")
        rows.append(row)
    return rows


def read_exit_rows(path: str | os.PathLike) -> list[tuple[int, int, float, float, float]]:
    """The rows of the exit log ``path``; FileNotFoundError, or ExitLogError naming the line."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: exit log not found")
    with open(p, encoding="utf-8", errors="replace") as f:
        return parse_exit_lines(f, str(p))


def last_exit_step(text: str, source: str = "exit log") -> int | None:
    """Step of the last exit in the text of an exit log, None if it has none (or no text)."""
    if not text:
        return None
    rows = parse_exit_lines(text.splitlines(), source)
    return rows[-1][0] if rows else None


def exit_log_lines(rows) -> list[str]:
    """The lines of an exit log holding ``rows`` (step, id, x, vx, vy; steps rounded to integers)."""
    return [EXIT_LOG_MAGIC, "# columns: " + " ".join(EXIT_LOG_COLUMNS)] + [
        f"{int(round(s))} {int(i)} {float(x)!r} {float(vx)!r} {float(vy)!r}" for s, i, x, vx, vy in rows]
