"""Repeat statistics and the goal verdicts of the pair-style benchmark (pure functions).

Rates are in steps per second; ratios are "ours : theirs" rates, so a ratio
above 1 means ours is faster. A verdict is decided from measured ratios only,
never from absolute times.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass


@dataclass(frozen=True)
class Stats:
    """best / median / worst of the repeats of one rate (steps/s); spread = (best - worst) / best."""

    best: float
    median: float
    worst: float
    n: int

    @property
    def spread(self) -> float:
        return (self.best - self.worst) / self.best


def stats(rates: list[float]) -> Stats:
    """Stats of a non-empty list of rates (ValueError if empty or not all positive)."""
    if not rates:
        raise ValueError("no repeats to summarize")
    if min(rates) <= 0:
        raise ValueError(f"rates must be > 0 steps/s, got {rates}")
    ordered = sorted(rates)
    return Stats(best=ordered[-1], median=statistics.median(ordered), worst=ordered[0], n=len(ordered))


@dataclass(frozen=True)
class Verdict:
    """ours : theirs for one goal.

    ratio: best-of-N ours / best-of-N theirs (the headline figure);
    pessimistic: worst ours / best theirs; optimistic: best ours / worst theirs;
    threshold: the goal (ratio >= threshold); text: what the measurements support.
    """

    ratio: float
    pessimistic: float
    optimistic: float
    threshold: float
    text: str

    @property
    def met(self) -> bool:
        """The goal is met on best-of-N ratios."""
        return self.ratio >= self.threshold


def verdict(ours: Stats, theirs: Stats, threshold: float) -> Verdict:
    """Compare two styles' repeat statistics against a minimum ratio ``threshold``."""
    ratio = ours.best / theirs.best
    pessimistic = ours.worst / theirs.best
    optimistic = ours.best / theirs.worst
    if pessimistic >= threshold:
        text = "MET (even worst-of-N ours vs best-of-N theirs)"
    elif ratio >= threshold:
        text = "MET on best-of-N, but within the run-to-run spread"
    elif optimistic >= threshold:
        text = "NOT MET on best-of-N (only the run-to-run spread reaches the goal)"
    else:
        text = "NOT MET (even best-of-N ours vs worst-of-N theirs)"
    return Verdict(ratio, pessimistic, optimistic, threshold, text)
