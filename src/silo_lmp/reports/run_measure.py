"""Key results of one finished run, measured from its folder (summary + exit log).

The flux and exit velocities come from ``analysis.measure_flux`` on the recycler's exit log
(every base crossing at its exact step), with a campaign's ``measure`` section (any object
with ``sample_steps``, ``n_blocks``, ``block_steps``, ``transient_steps``): blocks of
``block_steps`` after ``transient_steps`` (or, for an error-target run, the run's own blocks
and transient, every block it ran). Units: flux in grains per unit time, velocities in
length / time, steps, seconds.

The errors recorded (``RunResult``) are the honest ones of ``analysis.statistics.series_error``
(``flux_err`` with its method, effective samples and reliability; ``vy_err``, ``abs_vx_err``;
``rel_error`` = flux_err / flux); ``flux_sem``, ``vy_sem``, ``abs_vx_sem`` keep the paper's block
standard errors (sd over the blocks / sqrt(n_blocks)) for comparison with its numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ..analysis.exits import read_exit_log
from ..analysis.flux import FluxResult, measure_flux
from ..analysis.statistics import PAPER_BLOCK_STEPS
from ..run_folder import RunFolder, RunGeometry, RunSummary
from ..run_folder.campaign import RunResult
from ..run_folder.flow_rules import fitted_block_steps, fitted_sample_steps

#: n_blocks for an error-target run: every block it ran
ALL_BLOCKS = 10**9


@dataclass
class Measured:
    """One run: its summary, its flux measurement (None when it has no steady flux), key numbers
    (``key``: the ``RunResult`` a campaign index records)."""

    name: str
    folder: Path
    summary: RunSummary
    flux: FluxResult | None
    key: RunResult
    block_steps: int | None = None
    transient_steps: int | None = None
    values: dict = field(default_factory=dict)

    @property
    def geometry(self) -> RunGeometry:
        return self.summary.geometry


def measure_run(name: str, folder, measure) -> Measured:
    """Measure run ``name`` in ``folder``; errors of a too-short run go into ``key.flux_error``."""
    rf = RunFolder(folder)
    s = rf.summary
    st = s.steps
    dt = s.dt
    opened, final = st.hole_opened, st.final
    flow = final - opened if opened is not None and final is not None else 0
    wall = s.wall_time_s
    key = {"settle_steps": st.settle, "flow_steps": flow, "final_step": final,
           "wall_per_step": wall / final if wall and final else None}
    if s.settle_once is not None:
        key["pile_settle_steps"] = s.settle_once["pile_settle_steps"]
    log = rf.exit_log
    if not s.is_steady or not log.is_file() or flow <= 0:
        if log.is_file():
            key["n_exits"] = len(read_exit_log(log, dt))
        return Measured(name, rf.path, s, None, RunResult.new(**key))
    events = read_exit_log(log, dt)
    budget = s.flow_budget
    sample = fitted_sample_steps(flow, measure.sample_steps)
    if budget:
        block, n_blocks, transient = budget["block_steps"], ALL_BLOCKS, budget["transient_steps"]
    else:
        n_blocks = measure.n_blocks
        block = measure.block_steps or fitted_block_steps(flow, n_blocks, PAPER_BLOCK_STEPS)
        transient = measure.transient_steps
    steady = "auto" if transient is None else (opened + transient) * dt
    try:
        fr = measure_flux(events, opened * dt, final * dt, dt, block_steps=block, n_blocks=n_blocks, steady=steady,
                          sample_steps=sample, wall_per_time=key["wall_per_step"] / dt if key["wall_per_step"] else None)
    except ValueError as exc:
        key["flux_error"] = str(exc)
        return Measured(name, rf.path, s, None, RunResult.new(**key), block, transient)
    mean, sem = fr.flux.mean, fr.flux.sem
    fe, ve, xe = fr.flux_error, fr.vy_error, fr.abs_vx_error
    err = fe.error if fe is not None else math.nan
    key.update(flux=mean, flux_err=err, flux_err_method=fe.method if fe is not None else None,
               flux_n_eff=fe.n_eff if fe is not None else None, flux_reliable=fe.reliable if fe is not None else None,
               rel_error=err / mean if mean > 0 and math.isfinite(err) else None,
               vy=fr.mean_vy, vy_err=ve.error if ve is not None else None,
               abs_vx=fr.mean_abs_vx, abs_vx_err=xe.error if xe is not None else None,
               flux_sem=sem, vy_sem=fr.vy.sem, abs_vx_sem=fr.abs_vx.sem,
               n_blocks=fr.flux.n_blocks, block_steps=block, n_exits=fr.n_exits, steady_step=round(fr.t_steady / dt),
               statistical_inefficiency=fe.g if fe is not None else None)
    if budget:
        key["target_error"] = budget["target_error"]
        key["budget_stopped"] = budget["stopped"]
    return Measured(name, rf.path, s, fr, RunResult.new(**key), block, round(fr.t_steady / dt) - opened)
