"""Discharge rate (flux) and exit velocities from exit events.

Flux dN/dt is in grains per unit time; velocities in length/time. The protocol
follows the paper (Sec. III D): after the steady state is reached, the run is cut
into blocks of ``block_steps`` steps (default 1e4) and the mean, the sample
standard deviation over the blocks (default ten) and the standard error are
reported. The start of steady state is found automatically on a finer flux
series (bins of ``sample_steps``) with ``statistics.detect_equilibration``
(documented there), unless given.

The headline errors (``FluxResult.flux_error``, ``vy_error``, ``abs_vx_error``) come from
``statistics.series_error`` (blocking and the autocorrelation time, the larger; docs/statistics.md):

* flux: applied to the flux counted in **error bins** over the measured window (the blocks' span),
  ``bins_per_block`` bins per block, chosen so that a bin holds about ``EXITS_PER_ERROR_BIN``
  exits (at most one bin per step). Exits are events with times, so the bins can be as fine as we
  like: the error of the mean does not depend on the width for independent exits (Poisson:
  sqrt(N) / T for any width), while finer bins resolve every correlation (none is shorter than the
  time between two exits) and give blocking more levels and more blocks at its plateau. The bins
  tile the window, so their mean flux is the block mean;
* exit v_y and |v_x|: applied to the **per-exit series** (the exits of the window in time order):
  the measured quantity is the mean over exits (each exit weighted once, ``mean_vy``), and blocks
  of consecutive exits hold equal numbers of exits, so the block means average to exactly that
  mean (per-bin means would weight a bin with one exit like a bin with ten).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..run_folder.flow_rules import AUTO_TRANSIENT_BLOCKS
from .defaults import SAMPLE_STEPS  # noqa: F401  (default fine-series bin, steps)
from .errors import OptionError, RunTooShortError
from .exits import ExitEvents
from .options import check_series_size
from .statistics import (PAPER_BLOCK_STEPS, PAPER_N_BLOCKS, BlockStats, Equilibration, ErrorCurve, SeriesError,
                         block_stats, detect_equilibration, error_vs_length, series_error)

#: fewest blocks that give a standard deviation
MIN_BLOCKS = 2
#: error bins hold about this many exits on average (module docstring)
EXITS_PER_ERROR_BIN = 1.0
#: at most this many error bins over the window (memory and FFT size; 1e6 exits)
MAX_ERROR_BINS = 2**20


def bins_per_block(n_exits: int, n_blocks: int, block_steps: int) -> int:
    """Error bins per block: about EXITS_PER_ERROR_BIN exits each, at least 1 and at most one per step
    (and MAX_ERROR_BINS in all)."""
    m = int(round(n_exits / (n_blocks * EXITS_PER_ERROR_BIN))) if n_blocks else 1
    return max(1, min(m, int(block_steps), MAX_ERROR_BINS // max(1, n_blocks)))


@dataclass(frozen=True)
class FluxSeries:
    """Flux binned in time: edges (time), counts, flux = counts / width, mean vy and mean |vx| per bin (NaN if empty)."""

    edges: np.ndarray
    counts: np.ndarray
    flux: np.ndarray
    vy: np.ndarray
    abs_vx: np.ndarray

    @property
    def centres(self) -> np.ndarray:
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    def to_columns(self) -> dict:
        return {"t_lo": self.edges[:-1], "t_hi": self.edges[1:], "count": self.counts, "flux": self.flux,
                "vy": self.vy, "abs_vx": self.abs_vx}


#: an event closer than this fraction of the narrowest bin below an edge is on the edge (it goes to the
#: later bin): exit times (step * dt) and edges (start + k * width) are both rounded products, so an exit
#: at exactly the step of an edge could otherwise fall on either side of it
EDGE_TOLERANCE = 1e-9


def flux_series(events: ExitEvents, edges, closed_last: bool = False) -> FluxSeries:
    """Bin ``events`` by time on ``edges`` (time units, increasing); bins are half-open [lo, hi), an
    event at an edge (within EDGE_TOLERANCE of the narrowest bin) belongs to the bin it opens.

    closed_last: the last bin is closed, [lo, hi]: an event at the last edge (within the same
    tolerance) belongs to the last bin. For a series that ends where the run ends (single pass: an
    exit at the run's last step is an exit of the run); not for blocks followed by further blocks.
    """
    e = np.asarray(edges, dtype=float)
    if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0):
        raise ValueError("flux_series: edges must be an increasing 1-D array of >= 2 times")
    tol = EDGE_TOLERANCE * float(np.min(np.diff(e)))
    k = np.searchsorted(e, events.time + tol, side="right") - 1
    if closed_last:
        k[(k == e.size - 1) & (events.time <= e[-1] + tol)] = e.size - 2
    ok = (k >= 0) & (k < e.size - 1)
    k = k[ok]
    nb = e.size - 1
    counts = np.bincount(k, minlength=nb).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        vy = np.bincount(k, events.vy[ok], nb) / counts
        avx = np.bincount(k, np.abs(events.vx[ok]), nb) / counts
    return FluxSeries(e, counts, counts / np.diff(e), vy, avx)


@dataclass(frozen=True)
class FluxResult:
    """Steady flux measurement of one run.

    flux, vy, abs_vx: BlockStats over the blocks (grains/time, length/time);
    t_steady: start of the measured window (time); t_end; block_time; n_exits
    in the window; mean_vy, mean_abs_vx: means over all exits in the window;
    equilibration: how t_steady was found (None if given); steady_capped: the
    detected start was moved earlier to leave ``MIN_BLOCKS`` blocks; error: ``series_error``
    against run length on the error bins (its last point is ``flux_error``); series: the fine
    flux series of the whole run (bins of ``sample_steps``, for the steady-state detection).
    flux_error, vy_error, abs_vx_error: the headline errors (``SeriesError``, module docstring):
    flux on the error bins of the window (``flux_error.sample_time`` is their width), v_y and
    |v_x| on the per-exit series (their means are ``mean_vy`` and ``mean_abs_vx``). The block
    stats ``flux``, ``vy``, ``abs_vx`` are the paper's (sd over the blocks).
    """

    flux: BlockStats
    vy: BlockStats
    abs_vx: BlockStats
    t_steady: float
    t_end: float
    block_time: float
    n_exits: int
    mean_vy: float
    mean_abs_vx: float
    equilibration: Equilibration | None
    error: ErrorCurve | None
    series: FluxSeries
    steady_capped: bool = False
    flux_error: SeriesError | None = None
    vy_error: SeriesError | None = None
    abs_vx_error: SeriesError | None = None

    def plot(self, ax=None, label=None):
        """Flux against time with the measured window and its blocks; returns the Axes."""
        from ..plotting import plot_flux_series

        return plot_flux_series(self.series, self, ax=ax, label=label)

    def to_dict(self) -> dict:
        d = {"flux": self.flux.to_dict(), "vy": self.vy.to_dict(), "abs_vx": self.abs_vx.to_dict(),
             "t_steady": self.t_steady, "t_end": self.t_end, "block_time": self.block_time,
             "n_exits": self.n_exits, "mean_vy": self.mean_vy, "mean_abs_vx": self.mean_abs_vx}
        if self.equilibration is not None:
            eq = self.equilibration
            d["equilibration"] = {"method": eq.method, "t0_index": eq.t0, "g": eq.g, "n_eff": eq.n_eff,
                                  "capped_to_fit_blocks": self.steady_capped}
        if self.error is not None:
            d["statistical_inefficiency"] = self.error.g
        for k in ("flux_error", "vy_error", "abs_vx_error"):
            v = getattr(self, k)
            if v is not None:
                d[k] = v.to_dict()
        return d


def measure_flux(events: ExitEvents, t_start: float, t_end: float, dt: float | None = None,
                 block_steps: int = PAPER_BLOCK_STEPS, n_blocks: int = PAPER_N_BLOCKS, steady="auto",
                 sample_steps: int = SAMPLE_STEPS, method: str = "chodera",
                 wall_per_time: float | None = None,
                 min_transient_blocks: int = AUTO_TRANSIENT_BLOCKS) -> FluxResult:
    """Measure the steady flux of one run from its exit events.

    t_start, t_end: time span covered by the events (e.g. hole opening and last
    step); dt: time per step (default: the events', from the exit log or the dump); steady: "auto" (detect), a start time, or None (=
    t_start); at most ``n_blocks`` blocks of ``block_steps`` that fit after the
    start are used (at least ``MIN_BLOCKS``, else ValueError).

    min_transient_blocks: with ``steady="auto"`` the steady part never starts earlier than this
    many blocks after ``t_start`` (default ``AUTO_TRANSIENT_BLOCKS`` = 2, the transient every flow
    budget reserves; the paper discards 2e4 steps, two of its blocks). The fine-series detection
    alone can miss the start-up of the flow: in 3 of 8 replicas of the default scene it chose a
    start 0-1000 steps after the hole opened, and their first block (104.8 and 102.0 against about
    110 later) held the start-up (docs/statistics.md). When the run is too short for the floor and
    ``MIN_BLOCKS`` blocks, the start is moved earlier as for a late detection (``steady_capped``).
    """
    for name, v in (("block_steps", block_steps), ("n_blocks", n_blocks), ("sample_steps", sample_steps)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise OptionError(f"measure_flux: {name} must be a positive integer, got {v!r}")
    if not t_end > t_start:
        raise RunTooShortError(f"measure_flux: t_end ({t_end}) must exceed t_start ({t_start})")
    if steady not in ("auto", None):
        if isinstance(steady, bool) or not isinstance(steady, (int, float)) or not math.isfinite(steady):
            raise OptionError(f"steady start must be 'auto', None or a time, got {steady!r}")
        if not t_start <= steady < t_end:
            raise OptionError(f"steady start t = {steady:g} is outside the measured span [{t_start:g}, {t_end:g}) "
                              "(time units: step * dt; the span starts when the hole opens or the dump starts)")
    dt = events.dt if dt is None else dt
    if dt is None:
        raise OptionError("measure_flux: the events carry no time step: give dt")
    width = sample_steps * dt
    check_series_size((t_end - t_start) / width, "sample_steps", sample_steps)
    nfine = int(np.floor((t_end - t_start) / width + 1e-9))
    if nfine < 1:
        raise RunTooShortError(f"measure_flux: run of {(t_end - t_start) / dt:.0f} steps is shorter than one "
                               f"sample of {sample_steps} steps")
    fine = flux_series(events, t_start + width * np.arange(nfine + 1))
    eq = None
    block_time = block_steps * dt
    capped = False
    if steady == "auto":
        try:
            eq = detect_equilibration(fine.flux, method=method)
        except ValueError as exc:   # too few fine samples to detect the steady state
            raise RunTooShortError(f"{exc}: give the steady start (--steady TIME or none) or shorter "
                                   "--sample-steps") from None
        t_steady = t_start + eq.t0 * width
        if isinstance(min_transient_blocks, bool) or not isinstance(min_transient_blocks, (int, np.integer)) \
                or min_transient_blocks < 0:
            raise OptionError(f"measure_flux: min_transient_blocks must be an integer >= 0, got {min_transient_blocks!r}")
        floor = t_start + np.ceil(min_transient_blocks * block_time / width - 1e-9) * width
        t_steady = max(t_steady, floor)
        latest = t_end - MIN_BLOCKS * block_time  # keep room for MIN_BLOCKS blocks if the run allows it
        if t_steady > latest >= t_start:
            t_steady = t_start + np.floor((latest - t_start) / width + 1e-9) * width
            capped = True
    elif steady is None:
        t_steady = t_start
    else:
        t_steady = float(steady)
    nfit = int(np.floor((t_end - t_steady) / block_time + 1e-9))
    nb = min(n_blocks, nfit)
    if nb < MIN_BLOCKS:
        raise RunTooShortError(
            f"measure_flux: steady part lasts {(t_end - t_steady) / dt:.0f} steps (from t = {t_steady:g}), "
            f"too short for {MIN_BLOCKS} blocks of {block_steps} steps: run longer or use fewer block steps"
        )
    blocks = flux_series(events, t_steady + block_time * np.arange(nb + 1))
    t_stop = t_steady + nb * block_time
    win = events.window(t_steady, t_stop)
    m = bins_per_block(len(win), nb, block_steps)
    ebins = flux_series(events, t_steady + (block_time / m) * np.arange(nb * m + 1))
    flux_err = series_error(ebins.flux, block_time / m)
    err = error_vs_length(ebins.flux, block_time / m, wall_per_time) if ebins.flux.size >= 16 else None
    vy_err = series_error(win.vy) if len(win) else None
    avx_err = series_error(np.abs(win.vx)) if len(win) else None
    return FluxResult(block_stats(blocks.flux), block_stats(blocks.vy), block_stats(blocks.abs_vx), t_steady,
                      t_stop, block_time, len(win), float(np.mean(win.vy)) if len(win) else float("nan"),
                      float(np.mean(np.abs(win.vx))) if len(win) else float("nan"), eq, err, fine, capped,
                      flux_err, vy_err, avx_err)


def prefix_flux(events: ExitEvents, result: FluxResult, n_blocks: int) -> FluxResult:
    """The measurement of the first ``n_blocks`` blocks of ``result``'s window, as a run that stopped
    there measures them: the same steady start and block length, the flux error from
    ``series_error`` on error bins fitted to that prefix (``measure_flux`` with the start given).
    ``n_blocks`` equal to the result's own count gives its own numbers. events: the run's exits."""
    nb_all = result.flux.n_blocks
    if isinstance(n_blocks, bool) or not isinstance(n_blocks, (int, np.integer)) or not MIN_BLOCKS <= n_blocks <= nb_all:
        raise OptionError(f"prefix_flux: n_blocks must be an integer from {MIN_BLOCKS} to the result's {nb_all}, "
                          f"got {n_blocks!r}")
    dt = events.dt
    if dt is None:
        raise OptionError("prefix_flux: the events carry no time step")
    block_steps = int(round(result.block_time / dt))
    t0 = result.t_steady
    return measure_flux(events, t0, t0 + n_blocks * result.block_time, dt, block_steps=block_steps,
                        n_blocks=int(n_blocks), steady=None, sample_steps=max(1, min(SAMPLE_STEPS, block_steps)))
