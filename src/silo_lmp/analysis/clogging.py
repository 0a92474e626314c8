"""Clogging statistics of a silo whose jams are restarted by kicks (scene ``protocol.flow.unjam``;
beyond the paper, docs/friction.md).

A run's flow is cut at its kicks (the deck's ``silo-lmp: kick K at step S ...`` lines) into
*intervals*: from the hole opening to the first kick, from each kick to the next, from the last
kick to the end of the flow. An interval ends in a **jam** when a kick follows it (kicks come
only after a whole jam window without an exit) or when the deck printed its JAMMED line (kicks
used up); the last interval of a run that reached its length is **censored** (still flowing).

* avalanche size s: the exits in an interval (grains discharged between two jams); intervals
  with no exit are kicks that did not restart the flow (``failed_kicks``), not avalanches;
* time to jam: from the interval's start to its last exit (time units); censored intervals give
  a lower bound (their whole length);
* ``jam_probability(T)``: Kaplan-Meier estimate of the probability that a flow started by the
  hole opening or a kick has jammed within a time T, from the times to jam (censored included);
* ``exponential_tail``: maximum-likelihood scale s0 of an exponential tail
  n(s) ~ exp(-s / s0) of the sizes s >= s_min (continuous approximation: s0 = mean(s - s_min),
  standard error s0 / sqrt(n)), the form measured in silos by Zuriguel et al. (2005) and Janda et
  al. (2008).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..run_folder.log_lines import HOLE_OPENED, JAMMED, UNJAM_KICK


@dataclass(frozen=True)
class Intervals:
    """Per interval (arrays of equal length): start step, end step (next kick, or the end of the
    flow), size (exits), time_to_jam (time units; for censored ones the interval's length),
    jammed (bool). failed_kicks: intervals without an exit."""

    start: np.ndarray
    end: np.ndarray
    size: np.ndarray
    time_to_jam: np.ndarray
    jammed: np.ndarray

    @property
    def avalanche_sizes(self) -> np.ndarray:
        """Sizes of the intervals that ended in a jam and discharged at least one grain."""
        return self.size[self.jammed & (self.size > 0)]

    @property
    def failed_kicks(self) -> int:
        return int(np.sum(self.size[1:] == 0))

    def __len__(self) -> int:
        return int(self.start.size)


def intervals(exit_steps, kick_steps, opened: int, end: int, dt: float, ended_jammed: bool) -> Intervals:
    """Cut a flow from step ``opened`` to ``end`` at ``kick_steps``; ``exit_steps``: steps of the exits
    (exit log), ``ended_jammed``: the run ended with a jam (JAMMED line) rather than its length."""
    ex = np.sort(np.asarray(exit_steps, dtype=np.int64))
    kicks = np.sort(np.asarray(kick_steps, dtype=np.int64))
    starts = np.concatenate([[opened], kicks])
    ends = np.concatenate([kicks, [end]])
    size = np.empty(starts.size, dtype=np.int64)
    ttj = np.empty(starts.size)
    for k, (a, b) in enumerate(zip(starts, ends)):
        sel = ex[(ex > a) & (ex <= b)] if k else ex[(ex >= a) & (ex <= b)]
        size[k] = sel.size
        ttj[k] = ((sel[-1] if sel.size else a) - a) * dt
    jammed = np.ones(starts.size, dtype=bool)
    jammed[-1] = bool(ended_jammed)
    if not ended_jammed:
        ttj[-1] = (end - starts[-1]) * dt
    return Intervals(starts, ends, size, ttj, jammed)


def intervals_from_run(folder) -> Intervals:
    """``intervals`` of a run folder (its log.lammps, exits.log and summary.json)."""
    from ..run_folder import RunFolder
    from .exits import read_exit_log

    run = RunFolder(folder)
    log = run.log_file.read_text(errors="replace")
    s = run.summary
    opened = int(HOLE_OPENED.find(log)["step"])
    kicks = [int(k["step"]) for k in UNJAM_KICK.find_all(log)]
    ev = read_exit_log(run.exit_log, s.geometry.dt)
    return intervals(np.rint(ev.step).astype(np.int64), kicks, opened, int(s.steps.final), s.geometry.dt,
                     JAMMED.find(log) is not None)


def merge(parts) -> Intervals:
    """The intervals of several runs (seeds) together."""
    parts = list(parts)
    return Intervals(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                       ("start", "end", "size", "time_to_jam", "jammed")))


@dataclass(frozen=True)
class MeanSize:
    """Mean avalanche size with the censored last interval counted: for exponentially distributed
    sizes the maximum-likelihood mean is (all grains discharged, censored intervals included) /
    (avalanches ended by a jam), standard error mean / sqrt(jams). With no jam, ``lower_95`` is the
    one-sided 95 % lower bound exits / 3 (P(no jam) = exp(-exits / mean) = 5 %); else NaN."""

    mean: float
    err: float
    jams: int
    exits: int
    lower_95: float


def mean_size(iv: Intervals) -> MeanSize:
    """``MeanSize`` of intervals (failed kicks add neither grains nor avalanches)."""
    jams = int(np.sum(iv.jammed & (iv.size > 0)))
    exits = int(iv.size.sum())
    if jams == 0:
        return MeanSize(float("nan"), float("nan"), 0, exits, exits / -math.log(0.05))
    m = exits / jams
    return MeanSize(m, m / math.sqrt(jams), jams, exits, float("nan"))


def jam_probability(times, jammed, t) -> float:
    """Kaplan-Meier probability that a flow has jammed within time ``t``: 1 - prod over jam times
    t_i <= t of (1 - d_i / n_i), n_i the intervals still flowing at t_i (censored ones leave the
    risk set at their length)."""
    times, jammed = np.asarray(times, float), np.asarray(jammed, bool)
    surv = 1.0
    for ti in np.unique(times[jammed & (times <= t)]):
        at_risk = np.sum(times >= ti)
        d = np.sum((times == ti) & jammed)
        surv *= 1.0 - d / at_risk
    return 1.0 - surv


@dataclass(frozen=True)
class ExponentialTail:
    """n(s) ~ exp(-s / s0) for s >= s_min: s0, its standard error, n sizes used, the mean size of all
    avalanches and its standard error."""

    s0: float
    s0_err: float
    n: int
    s_min: int
    mean: float
    mean_err: float


def exponential_tail(sizes, s_min: int = 1) -> ExponentialTail:
    """Maximum-likelihood exponential tail of avalanche sizes >= s_min (see the module docstring)."""
    s = np.asarray(sizes, float)
    if s.size == 0:
        nan = float("nan")
        return ExponentialTail(nan, nan, 0, s_min, nan, nan)
    tail = s[s >= s_min] - s_min
    n = int(tail.size)
    s0 = float(tail.mean()) if n else float("nan")
    mean_err = float(s.std(ddof=1) / math.sqrt(s.size)) if s.size > 1 else float("nan")
    return ExponentialTail(s0, s0 / math.sqrt(n) if n else float("nan"), n, int(s_min), float(s.mean()), mean_err)


def ccdf(sizes) -> tuple[np.ndarray, np.ndarray]:
    """(s, fraction of sizes >= s) at each distinct size: the complementary cumulative distribution,
    a straight line on a log-linear plot for an exponential tail."""
    s = np.sort(np.asarray(sizes, float))
    u = np.unique(s)
    return u, np.array([np.mean(s >= v) for v in u])
