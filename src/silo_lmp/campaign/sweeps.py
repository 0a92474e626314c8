"""Expand a campaign's sweep into points: grid (every combination) times zip (element-wise).

A point is an ordered dict of the swept keys (grid keys first, in file order, the first
key varying slowest; then the zip keys) to one value each. Derived keys are computed later,
per run, from the run's scene (``plan``), because they may use defaults of the scene.
"""

from __future__ import annotations

import itertools

from .spec import SCENE_TOP_KEYS, Sweep, is_free_variable

__all__ = ["SCENE_TOP_KEYS", "expand", "is_free_variable"]


def expand(sweep: Sweep) -> list[dict]:
    """Every point of the sweep, in order; one empty point when nothing is swept."""
    grid_keys = list(sweep.grid)
    zip_keys = list(sweep.zip)
    n_zip = len(next(iter(sweep.zip.values()))) if zip_keys else 1
    points = []
    for combo in itertools.product(*(sweep.grid[k] for k in grid_keys)):
        for i in range(n_zip):
            p = dict(zip(grid_keys, combo))
            for k in zip_keys:
                p[k] = sweep.zip[k][i]
            points.append(p)
    return points
