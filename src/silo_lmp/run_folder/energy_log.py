"""The flow's energy-budget record (``energy.txt``, written when the scene asks: ``outputs.energy``)
and its one parser.

Format (docs/CONTRACTS.md, "Energy budget"): line 1 ``# silo-lmp energy budget v1 | columns: step ke
...`` (the columns of ``files.ENERGY_COLUMNS``), then one line per output step with those values.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .files import ENERGY_COLUMNS, ENERGY_MAGIC


class EnergyLogError(ValueError):
    """A malformed energy.txt (names the file and line)."""


def read_energy_log(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Columns of ``path`` as arrays keyed by ``ENERGY_COLUMNS``; FileNotFoundError, or EnergyLogError
    naming the file and line of a wrong header, wrong field count or a non-numeric field."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: energy budget record not found (outputs.energy of the scene)")
    rows = []
    with open(p, encoding="utf-8", errors="replace") as f:
        first = f.readline().rstrip("\n")
        if not first.startswith(ENERGY_MAGIC):
            raise EnergyLogError(f"{p}: line 1 is {first[:60]!r}, expected {ENERGY_MAGIC!r}")
        cols = tuple(first.split("columns:", 1)[1].split()) if "columns:" in first else ()
        if cols != ENERGY_COLUMNS:
            raise EnergyLogError(f"{p}: line 1: columns {cols}, expected {ENERGY_COLUMNS}")
        for ln, line in enumerate(f, start=2):
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            parts = s.split()
            if len(parts) != len(ENERGY_COLUMNS):
                raise EnergyLogError(f"{p}: line {ln}: {len(parts)} fields, expected {len(ENERGY_COLUMNS)}; "
                                     "truncated file?")
            try:
                rows.append([float(x) for x in parts])
            except ValueError:
                raise EnergyLogError(f"{p}: line {ln}: non-numeric field in {s[:60]!r}") from None
    a = np.array(rows, dtype=float).reshape(-1, len(ENERGY_COLUMNS))
    # fix print writes a line at each run's set-up too: at a chunk boundary of the flow the same step
    # appears twice, before and after the recycler's relocation; keep the later (both close the budget)
    if a.size:
        steps = a[:, 0]
        last = np.r_[steps[1:] != steps[:-1], True]
        a = a[last]
        if np.any(np.diff(a[:, 0]) <= 0):
            raise EnergyLogError(f"{p}: steps are not increasing")
    return {c: a[:, k] for k, c in enumerate(ENERGY_COLUMNS)}
