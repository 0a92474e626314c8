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
flow started (s; summed over the parts of a resumed run), flux (grains / time), its relative error and effective samples. Plain-``lmp`` decks keep a fixed length
(``protocol.flow.steps``): the loop needs Python between the runs.

A killed error-target run resumes mid-flow (``budget_hooks``; docs/CONTRACTS.md): the loop writes
the scene's checkpoints between chunks and prints its start and each check into the log
(``BUDGET_START``, ``BUDGET_CHECK``), from which ``run_scene(..., resume=True)`` restores it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from typing import TYPE_CHECKING

from pathlib import Path

from ..deck.checkpoint import WALL_SO_FAR, writes_checkpoints
from ..deck.writer import build
from ..run_folder.files import CHECKPOINT_FILES, CHECKPOINT_INDEX, EXIT_LOG, LOG_FILE
from ..run_folder.log_lines import BUDGET_CHECK, BUDGET_START, CHECKPOINT, FLOW_DONE, JAMMED
from ..scene.geometry import SiloLayout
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


def _checkpoint_file(k: int, every: int) -> str:
    """The restart file of the checkpoint after flow chunk ``k``: the deck's two files in turn (deck/checkpoint.py)."""
    a = CHECKPOINT_FILES[0].split(".")
    return f"{a[0]}.{(k // every) % 2 + 1}.{a[2]}"


def _number(text: str):
    """A value printed in a BUDGET_CHECK line: None, a bool, an int or a float (printed with repr: exact)."""
    if text in ("None", "True", "False"):
        return {"None": None, "True": True, "False": False}[text]
    v = float(text)
    return int(v) if text.lstrip("-").isdigit() else v


def _budget_fields(budget: FlowBudget) -> dict:
    return {"target": repr(float(budget.target_error)), "block": budget.block_steps, "transient": budget.transient,
            "min": budget.min_blocks, "max": budget.max_steps}


def restored_checks(log_text: str, budget: FlowBudget, dt: float, where: str = "log.lammps") -> tuple[float, list]:
    """(the run's wall time when the error-target flow started, s; the checks done, as history entries) from
    the log of a killed error-target run cut at its checkpoint; ResumeError if it was another budget."""
    from .resume import ResumeError

    start = BUDGET_START.find(log_text)
    if start is None:
        raise ResumeError(f"{where}: no error-target flow started in the killed run (it ran a fixed length); "
                          "resume it without an error target, or rerun without --resume")
    was = {k: start[k] for k in ("target", "block", "transient", "min", "max")}
    now = {k: str(v) for k, v in _budget_fields(budget).items()}
    if was != now:
        diff = ", ".join(f"{k} {was[k]} -> {now[k]}" for k in was if was[k] != now[k])
        raise ResumeError(f"{where}: the killed run had another error target ({diff}); resume with the same "
                          "target, or rerun without --resume")
    w0 = float(start["wall"])
    history = []
    for c in BUDGET_CHECK.find_all(log_text):
        steps = int(c["steps"])
        history.append({"flow_steps": steps, "time": steps * dt, "wall_s": round(float(c["wall"]) - w0, 3),
                        "blocks": int(c["blocks"]), "flux": _number(c["flux"]), "rel_error": _number(c["rel"]),
                        "n_eff": _number(c["neff"]), "reliable": bool(_number(c["reliable"]))})
    return w0, history


def budget_hooks(scene: Scene, budget: FlowBudget) -> RunHooks:
    """Hooks for ``run_scene``; run it with ``variables={"flow_steps": 0}`` (``budget_variables``).

    Checkpoints (the scene's ``protocol.flow.restart_every``, as in the deck's own flow loop): the
    deck's ``ckpt_chunks`` gives the interval in flow chunks (jam windows); after every that many
    chunks, unless the flow ends there, ``write_restart`` and a CHECKPOINT line in checkpoints.txt
    (the deck's two files in turn). The budget's state is the flow steps done (the checkpoint's step
    minus the hole's opening), the chunks done (the line's chunk) and the checks done, printed
    into the log as they happen (BUDGET_CHECK lines, kept when ``--resume`` cuts the log at the
    checkpoint). ``run_scene(..., resume=True)`` with these hooks runs the resume deck (no flow:
    ``flow_steps`` 0), then this loop from that state: the same chunks, the same checks, the same
    stop as the run that was not killed."""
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
    checkpointed = writes_checkpoints(SiloLayout(scene))

    def wall_now(lmp) -> float:
        """The run's wall time (s): LAMMPS's timer plus the parts before (the knob resume_wall)."""
        lmp.command("variable budget_t timer")
        before = lmp.extract_variable("resume_wall") if lmp.has_id("variable", "resume_wall") else None
        return float(lmp.extract_variable("budget_t")) + (float(before) if before not in (None, "", "unset") else 0.0)

    def after_deck(lmp) -> dict:
        lmp.command("variable jam_window equal ${jam_steps}")   # the deck's jam window (steps)
        window = int(lmp.extract_variable("jam_window"))
        # the recycler's exit count (the deck's f_recycle), read without re-parsing the exit log
        lmp.command("variable budget_exits equal f_recycle")
        resumed = lmp.has_id("variable", "resume_file")   # the resume deck defines it, in.silo does not
        step = int(lmp.extract_global("ntimestep"))
        checks = [budget.transient + c * budget.block_steps for c in budget.check_blocks()]
        if resumed:   # continue the killed run from its checkpoint (run_scene ... resume=True)
            opened = int(lmp.extract_variable("resume_start"))
            chunk = int(lmp.extract_variable("resume_chunk"))
            w0, history = restored_checks(Path(LOG_FILE).read_text(errors="replace"), budget, dt)
            done = step - opened
        else:
            opened, chunk, done, history = step, 0, 0, []
            w0 = wall_now(lmp)
            lmp.command(f'print "{BUDGET_START.deck(step=opened, wall=f"{w0:.3f}", **_budget_fields(budget))}"')
        every = int(lmp.extract_variable("ckpt_chunks")) if checkpointed else 0
        i = len(history)     # the next check
        reason = "max_steps"
        exits = int(round(lmp.extract_variable("budget_exits")))
        err, nb = None, 0
        while i < len(checks):
            end = min(checks[i], budget.max_steps)
            w = min(window, end - done)   # the deck's jam windows: a whole window without an exit is a jam
            lmp.command(f"variable flow_n equal {w}")
            lmp.command(line)
            done += w
            chunk += 1
            before, exits = exits, int(round(lmp.extract_variable("budget_exits")))
            jammed = w == window and exits == before
            if jammed:
                lmp.command(f'print "{JAMMED.deck(step="$(step)", steps=w, exits=exits)}"')
                reason = "jammed"
            if done >= end or jammed:
                lmp.command(f'print "{FLOW_DONE.deck(step="$(step)")}"')
                err, nb = flux_error(exit_steps(EXIT_LOG), opened, done, budget)  # cwd: the run folder
                ok = err is not None and err.mean > 0 and math.isfinite(err.rel_error)
                wall = wall_now(lmp)
                h = {"flow_steps": done, "time": done * dt, "wall_s": round(wall - w0, 3),
                     "blocks": nb if err is not None else 0,
                     "flux": err.mean / dt if err is not None else None,
                     "rel_error": err.rel_error if ok else None,
                     "n_eff": err.n_eff if err is not None and math.isfinite(err.n_eff) else None,
                     "reliable": err.reliable if err is not None else False}
                history.append(h)
                lmp.command('print "' + BUDGET_CHECK.deck(
                    step="$(step)", steps=done, blocks=h["blocks"], flux=repr(h["flux"]), rel=repr(h["rel_error"]),
                    neff=repr(h["n_eff"]), reliable=repr(bool(h["reliable"])), wall=f"{wall:.3f}") + '"')
                i += 1
                if jammed:
                    break
                if target_met(err, nb, budget):
                    reason = "target"
                    break
            if every and i < len(checks) and chunk % every == 0:   # never after the flow's last chunk
                name = _checkpoint_file(chunk, every)
                lmp.command(f"write_restart {name}")
                lmp.command("variable ckpt_wall timer")
                ck = CHECKPOINT.deck(file=name, step="$(step)", steps="${flow_steps}", start=opened, jam=window,
                                     chunk=chunk, chunks=every, exits="$(f_recycle)", kicks=0, wall=WALL_SO_FAR)
                lmp.command(f"print '{ck}' append {CHECKPOINT_INDEX}")
        last = history[-1]
        return {"flow_budget": {
            "target_error": budget.target_error, "block_steps": budget.block_steps, "min_blocks": budget.min_blocks,
            "max_steps": budget.max_steps, "transient_steps": budget.transient, "stopped": reason,
            "reached": reason == "target", "flow_steps": done, "hole_opened_step": opened,
            "blocks": last["blocks"], "flux": last["flux"],
            "flux_sem": last["flux"] * last["rel_error"] if last["rel_error"] is not None else None,
            "rel_error": last["rel_error"], "n_eff": last["n_eff"], "reliable": last["reliable"],
            "error_method": "analysis.statistics.series_error", "min_effective": MIN_EFFECTIVE_FOR_TARGET,
            "check_growth": CHECK_GROWTH, "flow_wall_s": round(wall_now(lmp) - w0, 3),
            "history": history}}

    def resume_check(out: Path, ck) -> None:
        """The killed run in ``out`` ran this error target and its checks fit the schedule (else ResumeError)."""
        from .resume import ResumeError

        log = Path(out) / LOG_FILE
        text = log.read_text(errors="replace") if log.is_file() else ""
        i = text.rfind(ck.line)
        _, history = restored_checks(text[: i if i >= 0 else len(text)], budget, dt, str(log))
        checks = [min(budget.transient + c * budget.block_steps, budget.max_steps) for c in budget.check_blocks()]
        done = [h["flow_steps"] for h in history]
        if done != checks[:len(done)] or len(done) >= len(checks) or (done and done[-1] > ck.step - ck.start):
            raise ResumeError(f"{log}: the error-target checks of the killed run ({done}) are not this target's "
                              f"schedule ({checks[:len(done) + 1]} ...); rerun without --resume")

    return RunHooks(after_deck=after_deck, resume_check=resume_check)


def budget_variables() -> dict:
    """Deck variables of an error-target run: the deck itself flows 0 steps."""
    return {"flow_steps": 0}
