"""Error target as a budget: flow block after block until the flux is known well enough.

``run_scene(scene, out, hooks=budget_hooks(scene, FlowBudget(target_error=0.01)),
variables=budget_variables())`` runs the deck with no flow (``flow_steps = 0``: settle, open
the hole), then, in the same in-process LAMMPS, the deck's own flow command again and again
with its length ``flow_n`` set to the next chunk: first the transient plus ``min_blocks``
blocks, then up to the next check. After each chunk, the recycler's exit log (flushed at the end
of every run; its first column is the step of each exit, docs/CONTRACTS.md) gives the flux after
the transient, counted in error bins of about one exit (``analysis.flux.bins_per_block``), and
its error from ``analysis.statistics.series_error`` (blocking and the autocorrelation time, the
larger: the same estimator and bins as ``measure_flux``'s headline ``flux_error``). The run
stops when

* the relative error error / mean is at most ``target_error``, and
* the error is reliable with at least ``MIN_EFFECTIVE_FOR_TARGET`` effective samples (an error
  from fewer has an error of its own above ~10 %: a stretch that looks quiet by chance would
  stop the run), and
* at least ``min_blocks`` blocks ran,

or when the flow reaches ``max_steps``. **Early-stopping bias** (docs/statistics.md): a rule
that stops when the error is small stops preferentially on stretches that look good; for a
count the relative error falls as the count rises (Poisson: 1 / sqrt(N)), so stopping on the
relative error favours high-flux stretches. The checks come only at block counts growing
geometrically by ``CHECK_GROWTH`` (min_blocks, x 1.5, ...: a handful of looks instead of one per
block), never before ``min_blocks`` and with the n_eff floor; tests/test_runner_blocks.py measures
the remaining bias of this rule on Poisson streams (below 0.2 of the final error).

Jams are detected as in the deck's own flow loop (deck/flow.py): each chunk runs in windows of
the deck's ``jam_steps``; a whole window without an exit prints the deck's JAMMED line and ends
the flow (``stopped: "jammed"``), so the runner reports the jam and its time to jam instead of
running a clogged silo to ``max_steps``.

The summary gets ``flow_budget``: the target, why it stopped, the error reached (rel_error,
n_eff, reliable) and, per check, flow steps, simulated time (time units), wall time since the
flow started (s), flux (grains / time), its relative error and effective samples. Plain-``lmp`` decks keep a fixed length
(``protocol.flow.steps``): the loop needs Python between the runs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from typing import TYPE_CHECKING

from ..deck.writer import build
from ..run_folder.files import EXIT_LOG
from ..run_folder.log_lines import FLOW_DONE, JAMMED
from ..scene.model import Scene
from .hooks import RunHooks

if TYPE_CHECKING:   # analysis is imported where it is used: campaign.spec imports this module at start-up
    from ..analysis.statistics import SeriesError

#: the deck's flow command starts with this (its length is the deck variable flow_n: one jam window
#: of the deck's flow loop, deck/flow.py; here set to each chunk)
FLOW_RUN = "run ${flow_n}"

#: default transient of an error-target run, in blocks (the paper protocol's 2e4 steps = 2 blocks of 1e4,
#: checked on the flux series in docs/validation.md)
from ..run_folder.flow_rules import AUTO_TRANSIENT_BLOCKS as DEFAULT_TRANSIENT_BLOCKS  # noqa: E402
#: flow modes whose exit log gives a steady flux (a single pass has none; "none" has no flow)
from ..run_folder.flow_rules import STEADY_FLOW_MODES  # noqa: E402  defined once, for every layer
#: the target is checked at block counts growing by this factor (module docstring: fewer looks)
CHECK_GROWTH = 1.5
#: the target counts only with at least this many effective samples (module docstring)
MIN_EFFECTIVE_FOR_TARGET = 50


@dataclass(frozen=True)
class FlowBudget:
    """Run the flow until the relative error of the flux (``series_error``, module docstring)
    reaches ``target_error`` with enough effective samples (at least ``min_blocks`` blocks of
    ``block_steps`` after ``transient_steps``, checked at geometrically growing block counts), or
    until ``max_steps`` flow steps. All lengths in steps; target_error 0.01 = 1 %."""

    target_error: float | None = None
    block_steps: int = 10000
    min_blocks: int = 5
    max_steps: int = 1_000_000
    transient_steps: int | None = None

    @property
    def transient(self) -> int:
        """Flow steps discarded before the blocks (default DEFAULT_TRANSIENT_BLOCKS blocks)."""
        return DEFAULT_TRANSIENT_BLOCKS * self.block_steps if self.transient_steps is None else self.transient_steps

    def check(self) -> None:
        """ValueError naming the field for values that cannot work."""
        if self.target_error is None or not 0.0 < self.target_error < 1.0:
            raise ValueError(f"target_error = {self.target_error!r}: a relative standard error between 0 and 1 "
                             "(0.01 = 1 %)")
        for k in ("block_steps", "max_steps"):
            if getattr(self, k) < 1:
                raise ValueError(f"{k} = {getattr(self, k)!r}: a positive number of steps")
        if self.min_blocks < 2:
            raise ValueError(f"min_blocks = {self.min_blocks!r}: at least 2 (a standard error needs 2 blocks)")
        if self.transient_steps is not None and self.transient_steps < 0:
            raise ValueError(f"transient_steps = {self.transient_steps!r}: >= 0 steps")
        need = self.transient + self.min_blocks * self.block_steps
        if self.max_steps < need:
            raise ValueError(f"max_steps = {self.max_steps}: >= transient + min_blocks x block_steps = {need}")

    def check_blocks(self) -> list[int]:
        """Block counts at which the target is checked: min_blocks, then x CHECK_GROWTH (at least +1)
        each time, up to the blocks that fit in max_steps (the last check is at the cap)."""
        cap = (self.max_steps - self.transient) // self.block_steps
        out = [self.min_blocks]
        while out[-1] < cap:
            out.append(min(cap, max(out[-1] + 1, math.ceil(out[-1] * CHECK_GROWTH))))
        return out


def exit_steps(path) -> np.ndarray:
    """Steps of the exits in an exit log (first column; ``#`` lines are comments)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # no exit yet: only the header
        a = np.loadtxt(path, comments="#", usecols=0, ndmin=1)
    return a.astype(np.int64)


def flux_error(steps, opened: int, flow_steps: int, budget: FlowBudget) -> tuple[SeriesError | None, int]:
    """(``series_error`` of the flux per step, number of blocks) over the blocks of
    ``budget.block_steps`` that fit in ``flow_steps`` after the hole opened at ``opened`` and the
    transient, counted in error bins of about one exit (``bins_per_block``; half-open bins
    [start, end) in steps); (None, nb) with fewer than 2 blocks."""
    from ..analysis.flux import bins_per_block
    from ..analysis.statistics import series_error

    nb = (flow_steps - budget.transient) // budget.block_steps
    if nb < 2:
        return None, nb
    s0 = opened + budget.transient
    steps = np.asarray(steps)
    inside = (steps >= s0) & (steps < s0 + nb * budget.block_steps)
    m = bins_per_block(int(inside.sum()), nb, budget.block_steps)
    k = ((steps[inside] - s0) * m) // budget.block_steps     # integer arithmetic: exact bin of each step
    counts = np.bincount(k, minlength=nb * m).astype(float)
    return series_error(counts * m / budget.block_steps), nb


def target_met(err: SeriesError | None, nb: int, budget: FlowBudget) -> bool:
    """The stop rule of the module docstring."""
    return (err is not None and nb >= budget.min_blocks and err.reliable and err.n_eff >= MIN_EFFECTIVE_FOR_TARGET
            and err.mean > 0 and err.rel_error <= budget.target_error)


def flow_command(scene: Scene) -> str:
    """The deck's own flow command (its length is the deck variable ``flow_n``)."""
    lines = [line for line in build(scene).text.splitlines() if line.startswith(FLOW_RUN)]
    if len(lines) != 1:  # pragma: no cover - guards against a changed deck writer
        raise RuntimeError(f"the deck has {len(lines)} flow commands starting with {FLOW_RUN!r}, expected one")
    return lines[0]


def budget_hooks(scene: Scene, budget: FlowBudget) -> RunHooks:
    """Hooks for ``run_scene``; run it with ``variables={"flow_steps": 0}`` (``budget_variables``)."""
    budget.check()
    scene = scene.normalised()
    if scene.protocol.flow.mode not in STEADY_FLOW_MODES:
        raise ValueError(f"protocol.flow.mode = {scene.protocol.flow.mode!r}: an error target needs a steady flux "
                         f"({', '.join(STEADY_FLOW_MODES)})")
    if scene.protocol.flow.unjam is not None:
        raise ValueError("protocol.flow.unjam: an error target measures a steady flux, and kicks that restart "
                         "jams (clogging statistics) are not one: drop run.flow (fixed length) or the unjam")
    line = flow_command(scene)
    dt = scene.dt

    def after_deck(lmp) -> dict:
        t_flow = time.perf_counter()
        opened = int(lmp.extract_global("ntimestep"))
        lmp.command("variable jam_window equal ${jam_steps}")   # the deck's jam window (steps)
        window = int(lmp.extract_variable("jam_window"))
        # the recycler's exit count (the deck's f_recycle), read without re-parsing the exit log
        lmp.command("variable budget_exits equal f_recycle")
        done, history, err, nb = 0, [], None, 0
        checks = [budget.transient + c * budget.block_steps for c in budget.check_blocks()]
        reason = "max_steps"
        exits = 0
        for target_steps in checks:
            n = min(target_steps, budget.max_steps) - done
            ran = 0
            while ran < n:   # the deck's jam windows: a whole window without an exit is a jam
                w = min(window, n - ran)
                lmp.command(f"variable flow_n equal {w}")
                lmp.command(line)
                ran += w
                before, exits = exits, int(round(lmp.extract_variable("budget_exits")))
                if w == window and exits == before:
                    lmp.command(f'print "{JAMMED.deck(step="$(step)", steps=w, exits=exits)}"')
                    reason = "jammed"
                    break
            lmp.command(f'print "{FLOW_DONE.deck(step="$(step)")}"')
            done += ran
            err, nb = flux_error(exit_steps(EXIT_LOG), opened, done, budget)  # cwd: the run folder
            ok = err is not None and err.mean > 0 and math.isfinite(err.rel_error)
            history.append({"flow_steps": done, "time": done * dt, "wall_s": round(time.perf_counter() - t_flow, 3),
                            "blocks": nb if err is not None else 0,
                            "flux": err.mean / dt if err is not None else None,
                            "rel_error": err.rel_error if ok else None,
                            "n_eff": err.n_eff if err is not None and math.isfinite(err.n_eff) else None,
                            "reliable": err.reliable if err is not None else False})
            if reason == "jammed":
                break
            if target_met(err, nb, budget):
                reason = "target"
                break
        last = history[-1]
        return {"flow_budget": {
            "target_error": budget.target_error, "block_steps": budget.block_steps, "min_blocks": budget.min_blocks,
            "max_steps": budget.max_steps, "transient_steps": budget.transient, "stopped": reason,
            "reached": reason == "target", "flow_steps": done, "hole_opened_step": opened,
            "blocks": last["blocks"], "flux": last["flux"],
            "flux_sem": last["flux"] * last["rel_error"] if last["rel_error"] is not None else None,
            "rel_error": last["rel_error"], "n_eff": last["n_eff"], "reliable": last["reliable"],
            "error_method": "analysis.statistics.series_error", "min_effective": MIN_EFFECTIVE_FOR_TARGET,
            "check_growth": CHECK_GROWTH, "flow_wall_s": round(time.perf_counter() - t_flow, 3),
            "history": history}}

    return RunHooks(after_deck=after_deck)


def budget_variables() -> dict:
    """Deck variables of an error-target run: the deck itself flows 0 steps."""
    return {"flow_steps": 0}
