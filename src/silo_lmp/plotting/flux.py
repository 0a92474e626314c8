"""Flux against time (with the steady window and blocks) and standard error against run/wall time."""

from __future__ import annotations

import numpy as np

from ._axes import get_axes


def plot_flux_series(series, result=None, ax=None, label=None):
    """Step plot of a FluxSeries (grains/time); with a FluxResult, shade the steady window and draw the blocks."""
    ax = get_axes(ax)
    ax.stairs(series.flux, series.edges, label=label or "flux (fine bins)")
    if result is not None:
        ax.axvspan(result.t_steady, result.t_end, color="0.9", zorder=0, label="measured (steady)")
        e = result.t_steady + result.block_time * np.arange(result.flux.n_blocks + 1)
        ax.stairs(np.asarray(result.flux.block_values), e, color="C3", lw=2, label="blocks")
        ax.axhline(result.flux.mean, color="C3", ls="--", lw=1)
    ax.set_xlabel("time")
    ax.set_ylabel("flux dN/dt (grains / time)")
    ax.legend(fontsize="small")
    return ax


def plot_error_curve(curve, ax=None, x: str = "run_time", label=None):
    """Standard error of the mean flux (``series_error`` of the first n samples) against run length
    (``x="run_time"``) or wall time (``"wall_time"``), log-log; the label gives the whole series'
    effective samples and statistical inefficiency g (its last point is the run's flux_error)."""
    ax = get_axes(ax)
    xs = curve.run_time if x == "run_time" else curve.wall_time
    if xs is None:
        raise ValueError("plot_error_curve: this curve has no wall time (run summary lacked it)")
    if label is None:
        label = f"g = {curve.g:.2f}"
        if curve.n_eff is not None:
            label = f"n_eff = {curve.n_eff[-1]:.0f}, " + label
    ax.loglog(xs, curve.sem, "o-", label=label)
    ref = curve.sem[-1] * np.sqrt(xs[-1] / xs)
    ax.loglog(xs, ref, "k:", lw=1, label=r"$\propto t^{-1/2}$")
    ax.set_xlabel("simulated time" if x == "run_time" else "wall time (s)")
    ax.set_ylabel("standard error of flux")
    ax.legend(fontsize="small")
    return ax
