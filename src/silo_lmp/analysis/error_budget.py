"""Error against run time, as a budget: what the measured runs say about longer ones.

Per run, from its headline flux error ``FluxResult.flux_error`` (``statistics.series_error`` of
the flux in error bins over the measured window, docs/statistics.md): mean m, standard deviation
s of the bins (ddof = 1), statistical inefficiency g = N / n_eff, so the relative standard error
after n bins is e(n) = s sqrt(g / n) / m (equal to the headline at the run's own length). The
flow needed for a target e is n_e = g (s / (m e))^2 bins; its predicted wall time on this
machine is the run's measured wall time per step times (settle + transient + n_e bin steps)
steps. ``sample_steps`` in the rows is the error bins' width in steps (may be fractional). The
curves e against run length and wall time are ``ErrorCurve`` of ``measure_flux`` (the same bins).

For the set: the error of the fitted Beverloo k and C against the campaign's total wall time,
re-fitting on prefixes of every run's blocks (first 1/P, 2/P, ... of them; at least 2 blocks).

Units: steps, simulated time (time units), wall seconds; errors relative (0.01 = 1 %).
Pure computation on measured runs (``reports.run_measure.Measured``); the tables and figures
are written by ``reports.error_budget``.
"""

from __future__ import annotations

import math

import numpy as np

from .beverloo import fit_beverloo

#: relative errors the budget predicts the wall time for
TARGETS = (0.01, 0.02, 0.05)
#: fewest blocks per run in a prefix re-fit (a standard error needs 2)
MIN_PREFIX_BLOCKS = 2


def run_budget(m) -> dict | None:
    """The budget of one measured run (``reports.run_measure.Measured``), or None without a flux."""
    fr = m.flux
    fe = fr.flux_error if fr is not None else None
    if fe is None or fe.n < 2 or not math.isfinite(fe.error) or fe.sample_time is None:
        return None
    mean, std, g = fe.mean, fe.std, fe.g
    dt = m.geometry.dt
    sample_steps = fe.sample_time / dt
    key = m.key
    wps = key.get("wall_per_step")
    settle = key.get("settle_steps") or 0
    transient = m.transient_steps or 0
    out = {"run": m.name, "hole": m.geometry.hole, "flux": mean, "std_fine": std, "g": g, "n_eff": fe.n_eff,
           "reliable": fe.reliable,
           "sample_steps": sample_steps, "flow_steps": key.get("flow_steps"), "wall_time_s": m.summary.wall_time_s,
           "wall_per_step": wps, "rel_error_blocks": (key.get("flux_sem") / key.get("flux")
                                                                 if key.get("flux_sem") is not None and key.get("flux")
                                                                 else None),
           "rel_error_fine": fe.rel_error if mean > 0 else None}
    for t in TARGETS:
        tag = f"{round(t * 100)}pct"
        if mean > 0:
            n = g * (std / (mean * t)) ** 2
            steps = transient + n * sample_steps
            out[f"flow_steps_to_{tag}"] = math.ceil(steps)
            out[f"wall_s_to_{tag}"] = (settle + steps) * wps if wps else None
        else:
            out[f"flow_steps_to_{tag}"] = out[f"wall_s_to_{tag}"] = None
    return out


def set_totals(rows: list[dict]) -> dict:
    """The set's predicted wall time to each target: the sum over runs (None if a run has no prediction)."""
    totals = {}
    for t in TARGETS:
        tag = f"{round(t * 100)}pct"
        w = [r[f"wall_s_to_{tag}"] for r in rows]
        totals[f"wall_s_to_{tag}"] = float(sum(w)) if all(v is not None for v in w) else None
    return totals


def error_curve(m):
    """(wall seconds, relative error, steady run time) of the run's error curve: the wall time counts
    the run's settling and transient too (what a run of that length costs)."""
    c = m.flux.error
    if c is None or c.wall_time is None:
        return None
    mean = m.flux.flux.mean
    if not mean > 0:
        return None
    before = ((m.key.get("settle_steps") or 0) + (m.transient_steps or 0)) * (m.key.get("wall_per_step") or 0)
    return np.asarray(c.wall_time) + before, np.asarray(c.sem) / mean, np.asarray(c.run_time)


def prefix_fits(measured, d: float, min_ratio: float, prefixes: int, pile_wall_s: float = 0.0) -> list[dict]:
    """Beverloo k and C (with errors) re-fitted on prefixes of every run's blocks, against the
    total wall time those prefixes cost (settle + transient + blocks of every run, + piles)."""
    runs = [m for m in measured if m.flux is not None and m.key.get("wall_per_step")]
    if len(runs) < 3 or prefixes < 1:
        return []
    rows = []
    for i in range(1, prefixes + 1):
        D, y, e, wall = [], [], [], pile_wall_s
        for m in runs:
            blocks = np.asarray(m.flux.flux.block_values, float)
            nb = min(blocks.size, max(MIN_PREFIX_BLOCKS, math.ceil(blocks.size * i / prefixes)))
            b = blocks[:nb]
            D.append(m.geometry.hole)
            y.append(b.mean())
            e.append(b.std(ddof=1) / math.sqrt(nb))
            steps = (m.key.get("settle_steps") or 0) + (m.transient_steps or 0) + nb * m.block_steps
            wall += steps * m.key.wall_per_step
        e = np.asarray(e)
        err = e if np.all(e > 0) else None
        try:
            f = fit_beverloo(np.asarray(D), np.asarray(y), err, d, min_ratio, n_bootstrap=0)
        except (ValueError, RuntimeError) as exc:
            rows.append({"fraction": i / prefixes, "wall_s": wall, "error": str(exc)})
            continue
        rows.append({"fraction": i / prefixes, "wall_s": wall, "k": f.params["k"], "k_err": f.errors["k"],
                     "C": f.params["C"], "C_err": f.errors["C"], "C_rel_err": f.errors["C"] / f.params["C"]})
    return rows
